// The study's JSON summary: settings, timings and their ratios, per case, method and mode the
// largest and mean standard deviation.
#include <algorithm>

#include "report/report_detail.hpp"
#include "spinvar/io/json_writer.hpp"
#include "spinvar/methods/method.hpp"

namespace spinvar::detail {

namespace json = boost::json;

std::string report_json(const StudyResult& r, const Layout& l, const std::vector<Stats>& stats) {
  json::object o;
  o["study"] = r.study;
  o["plugin"] = r.plugin;
  o["threads"] = r.threads;
  o["seconds"] = json_number(r.seconds);
  o["settings"] = r.settings;

  json::array timings;
  json::object ratios;
  for (const auto& t : r.timings) {
    timings.push_back(json::object{{"method", t.method},
                                   {"seconds", json_number(t.seconds)},
                                   {"cpu_seconds", json_number(t.cpu_seconds)},
                                   {"evaluations", t.evaluations}});
    if (t.method == baseline_method || !find_timing(r, baseline_method)) continue;
    auto ratio = ratio_to_baseline(r, t);
    ratios[t.method + "/" + std::string(baseline_method)] =
        ratio ? json_number(*ratio) : json::value(nullptr);
  }
  o["timings"] = std::move(timings);
  // Per case, like with like: each method with the shared steps it needs, wall and CPU time,
  // and the CPU-time ratio to first order on the same case (the paper's ratio is per example).
  json::array per_case;
  for (const CaseTiming& t : r.case_timings) {
    const auto base = std::find_if(
        r.case_timings.begin(), r.case_timings.end(),
        [&](const auto& b) { return b.case_name == t.case_name && b.method == baseline_method; });
    const bool has_ratio = base != r.case_timings.end() && base->cpu_seconds > 0;
    per_case.push_back(json::object{
        {"case", t.case_name},
        {"method", t.method},
        {"wall_seconds", json_number(t.wall_seconds)},
        {"cpu_seconds", json_number(t.cpu_seconds)},
        {"evaluations", t.evaluations},
        {"cpu_ratio_to_first_order",
         has_ratio ? json_number(t.cpu_seconds / base->cpu_seconds) : json::value(nullptr)}});
  }
  o["case_timings"] = std::move(per_case);
  o["ratios"] = std::move(ratios);
  if (const auto& p = r.paper)
    o["paper_ratio"] = json::object{{"monte_carlo/first_order", p->ratio},
                                    {"first_order_seconds", p->first_order_seconds},
                                    {"monte_carlo_seconds", p->monte_carlo_seconds},
                                    {"table", p->table}};

  json::array cases, methods, modes, outputs;
  for (const auto& c : l.cases) cases.push_back(json::string(c));
  for (const auto& m : l.methods) methods.push_back(json::string(m));
  for (int m : l.modes) modes.push_back(m);
  json::array quantities;
  for (Quantity q : l.quantities) quantities.push_back(json::string(to_string(q)));
  for (const auto& n : r.output_names) outputs.push_back(json::string(n));
  o["cases"] = std::move(cases);
  o["methods"] = std::move(methods);
  o["modes"] = std::move(modes);
  o["quantities"] = std::move(quantities);
  o["output_names"] = std::move(outputs);
  json::array units;
  for (const auto& u : r.output_units) units.push_back(json::string(u));
  o["output_units"] = std::move(units);

  json::array summary;
  for (const auto& s : stats)
    summary.push_back(json::object{{"case", s.case_name},
                                   {"method", s.method},
                                   {"mode", s.mode},
                                   {"quantity", to_string(s.quantity)},
                                   {"max_std", json_number(s.max_std)},
                                   {"speed_at_max_std", json_number(s.speed_at_max)},
                                   {"mean_std", json_number(s.mean_std)},
                                   {"points", s.points},
                                   {"used_points", s.used},
                                   {"evaluations", s.evaluations},
                                   {"seconds", json_number(s.seconds)}});
  o["summary"] = std::move(summary);
  json::array orders, critical;
  for (double k : r.engine_orders) orders.push_back(k);
  for (const CriticalSpeedRow& c : r.critical_speeds)
    critical.push_back(json::object{{"case", c.case_name},
                                    {"mode", c.mode},
                                    {"order", c.order},
                                    {"speed", json_number(c.speed)},
                                    {"std", json_number(c.std)},
                                    {"status", to_string(c.status)}});
  o["engine_orders"] = std::move(orders);
  o["critical_speeds"] = std::move(critical);

  return json_text(o);
}

}  // namespace spinvar::detail
