#include "spinvar/study/study.hpp"

#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "spinvar/common/errors.hpp"
#include "study/study_detail.hpp"

namespace spinvar {

namespace detail {

namespace json = boost::json;
namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Study sections

std::vector<ToleranceCase> read_cases(const Reader& r, const json::value& v,
                                      const ParameterSet& params,
                                      const std::vector<double>& values) {
  const std::string path = "cases";
  const json::array& a = r.nonempty_array(v, path);
  std::vector<ToleranceCase> cases;
  for (std::size_t i = 0; i < a.size(); ++i)
    cases.push_back(read_case(r, a[i], index_path(path, i), params, values, cases));
  return cases;
}

// The options of one method at `path`: its own reader, or none at all.
MethodSpec read_method_options(const Reader& r, const Method& method, const json::value& v,
                               const std::string& path) {
  const json::object& o = r.object(v, path);
  MethodSpec m{&method, {}};
  if (method.read_options) {
    m.options = method.read_options(r, o, path);
    return m;
  }
  if (!o.empty()) {
    std::vector<std::string> with;
    for (const Method* k : methods())
      if (k->read_options) with.emplace_back(k->name);
    r.fail(join_path(path, o.begin()->key()),
           "unknown key " + in_quotes(o.begin()->key()) + " ('" + std::string(method.name) +
               "' takes no options; these methods take options: " + join_list(with) + ")");
  }
  return m;
}

// What "methods" holds, for the messages of a missing or empty list.
std::string methods_field() {
  return "a list of methods, each one of: " + join_list(method_names());
}

std::vector<MethodSpec> read_methods(const Reader& r, const json::value& v) {
  const std::string path = "methods";
  auto method_of = [&](const std::string& name, const std::string& p) -> const Method& {
    if (const Method* m = find_method(name)) return *m;
    r.fail(p, unknown_method_message(name));
  };

  const json::array& a = r.array(v, path);
  if (a.empty()) r.fail(path, "expected a non-empty array, got [] (" + methods_field() + ")");
  std::vector<MethodSpec> methods;
  std::vector<std::size_t> first_at;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string p = index_path(path, i);
    MethodSpec m;
    if (a[i].is_string()) {
      m = read_method_options(r, method_of(std::string(a[i].get_string()), p), json::object(), p);
    } else if (a[i].is_object()) {
      const json::object& o = a[i].get_object();
      if (o.size() != 1)
        r.fail(p, "expected a method name or an object with one key, the method name, got " +
                      std::to_string(o.size()) + " keys");
      const std::string name(o.begin()->key());
      const std::string pm = join_path(p, name);
      m = read_method_options(r, method_of(name, pm), o.begin()->value(), pm);
    } else {
      r.expected(p, "a method name or {\"monte_carlo\": {...}}", a[i], true);
    }
    for (std::size_t j = 0; j < methods.size(); ++j)
      if (methods[j].method == m.method)
        r.fail(p, "method '" + std::string(m.name()) + "' is listed twice (first at " +
                      index_path(path, first_at[j]) + ")");
    methods.push_back(std::move(m));
    first_at.push_back(i);
  }
  return methods;
}

// The optional "paper" field: published timings of first order and Monte Carlo to compare with.
PaperTiming read_paper(const Reader& r, const json::value& v) {
  const std::string path = "paper";
  const json::object& o = r.object(v, path);
  r.check_keys(o, path, {"table", "first_order_seconds", "monte_carlo_seconds", "ratio"});
  for (std::string_view key : {"table", "first_order_seconds", "monte_carlo_seconds"})
    r.required(o, path, key);
  PaperTiming t;
  t.table = r.nonempty_string(o.at("table"), path + ".table");
  auto positive = [&](std::string_view key) {
    const std::string p = join_path(path, key);
    const json::value& x = o.at(key);
    const double d = r.number(x, p);
    if (!(d > 0)) r.expected(p, "a positive number of seconds", x);
    return d;
  };
  t.first_order_seconds = positive("first_order_seconds");
  t.monte_carlo_seconds = positive("monte_carlo_seconds");
  const double quotient = t.monte_carlo_seconds / t.first_order_seconds;
  t.ratio = quotient;
  if (o.contains("ratio")) {
    // The published ratio is rounded; one that disagrees with the two times is a typo.
    t.ratio = positive("ratio");
    if (std::fabs(t.ratio - quotient) > 0.01 * quotient)
      r.fail(path + ".ratio", "expected monte_carlo_seconds / first_order_seconds (" +
                                  format_number(quotient) + ") to within 1 %, got " +
                                  value_text(o.at("ratio")));
  }
  return t;
}

}  // namespace detail

using namespace detail;

Study load_study(const StudyDocument& document, const ParametersOf& parameters_of) {
  const Reader r(document.file.string());
  Study s;
  s.file = document.file;
  s.source = document.source;
  const json::object& doc = s.source;

  r.check_keys(doc, "",
               {"study", "description", "plugin", "model", "set", "speeds", "modes", "quantities",
                "engine_orders", "cases", "methods", "paper", "units"});
  // All required fields up front, so one run reports the first missing one in schema order.
  for (std::string_view key : {"study", "plugin", "speeds", "modes", "cases", "methods"})
    r.required(doc, "", key, key == "methods" ? methods_field() : "");

  const ParameterSet params = read_header(r, s, parameters_of);
  s.speeds = read_speeds(r, doc.at("speeds"), "speeds");
  s.modes = read_modes(r, doc.at("modes"));
  if (const json::value* q = doc.if_contains("quantities")) s.quantities = read_quantities(r, *q);
  s.cases = read_cases(r, doc.at("cases"), params, s.parameters);
  s.methods = read_methods(r, doc.at("methods"));
  // The closed form gives only the damped frequency: a study asking for none would get no rows.
  for (std::size_t i = 0; i < s.methods.size(); ++i)
    if (s.methods[i].method && s.methods[i].method->frequency_only &&
        quantity_index(s.quantities, Quantity::frequency) == s.quantities.size())
      r.fail(index_path("methods", i),
             "method '" + std::string(s.methods[i].name()) +
                 "' gives only the damped frequency: add \"frequency\" to quantities or drop it");
  if (const json::value* e = doc.if_contains("engine_orders")) {
    const json::array& a = r.array(*e, "engine_orders");
    if (a.size() > 20)
      r.fail("engine_orders", "expected at most 20 orders, got " + std::to_string(a.size()));
    s.engine_orders.clear();
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string p = index_path("engine_orders", i);
      const double k = r.number(a[i], p);
      if (!(k > 0 && k <= 1000))
        r.expected(p, "an order above 0 and at most 1000 (1: once per revolution)", a[i]);
      if (std::find(s.engine_orders.begin(), s.engine_orders.end(), k) != s.engine_orders.end())
        r.fail(p, "order " + format_number(k) + " is listed twice");
      s.engine_orders.push_back(k);
    }
  }
  if (const json::value* p = doc.if_contains("paper")) s.paper = read_paper(r, *p);
  if (const json::value* u = doc.if_contains("units")) {
    const std::string text = r.string(*u, "units");
    const auto unit = frequency_unit(text);
    if (!unit)
      r.fail("units", "expected one of \"rad/s\", \"Hz\", \"rpm\", got " + in_quotes(text) +
                          suggestion(text, {"rad/s", "Hz", "rpm"}));
    s.units = *unit;
  }
  return s;
}

Study load_study(const std::filesystem::path& file, const ParametersOf& parameters_of) {
  // The kind is the caller's choice here: the reader checks it.
  return load_study(StudyDocument{file, parse_object_file(file), {}}, parameters_of);
}

}  // namespace spinvar
