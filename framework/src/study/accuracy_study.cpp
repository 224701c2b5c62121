#include "spinvar/study/accuracy_study.hpp"

#include <algorithm>

#include "spinvar/common/contract.hpp"
#include "spinvar/common/errors.hpp"
#include "spinvar/io/number_text.hpp"
#include "spinvar/io/text_table.hpp"
#include "spinvar/uncertainty/collocation.hpp"
#include "study/study_detail.hpp"

namespace spinvar {

using namespace detail;

namespace {

// The text of an option's value in a setting: numbers as written, strings bare.
std::string option_text(const json::value& v) {
  if (v.is_string()) return std::string(v.get_string());
  if (v.is_int64()) return std::to_string(v.get_int64());
  if (v.is_uint64()) return std::to_string(v.get_uint64());
  if (v.is_double()) return number_text(v.get_double());
  return json::serialize(v);
}

std::string setting_text(const json::object& o) {
  std::string s;
  for (const auto& kv : o) {
    if (!s.empty()) s += ' ';
    s += std::string(kv.key()) + "=" + option_text(kv.value());
  }
  return s.empty() ? "-" : s;
}

const Method& method_named(const Reader& r, const std::string& name, const std::string& path) {
  if (const Method* m = find_method(name)) return *m;
  r.fail(path, unknown_method_message(name));
}

MethodSpec spec_of(const Reader& r, const Method& m, const json::object& o,
                   const std::string& path) {
  MethodSpec s{&m, {}};
  if (m.read_options) {
    s.options = m.read_options(r, o, path);
  } else if (!o.empty()) {
    r.fail(join_path(path, o.begin()->key()), "unknown key " + in_quotes(o.begin()->key()) + " ('" +
                                                  std::string(m.name) + "' takes no options)");
  }
  return s;
}

// One entry of "methods": a name, or {name: {options}} where one option may be an array of
// values, each one setting.
void read_entry(const Reader& r, const json::value& v, const std::string& p,
                std::vector<AccuracySetting>& out) {
  if (v.is_string()) {
    const std::string name(v.get_string());
    out.push_back({spec_of(r, method_named(r, name, p), {}, p), "-"});
    return;
  }
  if (!v.is_object())
    r.expected(p, "a method name or {\"monte_carlo\": {\"samples\": [...]}}", v, true);
  const json::object& e = v.get_object();
  if (e.size() != 1)
    r.fail(p, "expected a method name or an object with one key, the method name, got " +
                  std::to_string(e.size()) + " keys");
  const std::string name(e.begin()->key());
  const std::string pm = join_path(p, name);
  const Method& m = method_named(r, name, pm);
  const json::object& o = r.object(e.begin()->value(), pm);
  std::string swept;
  for (const auto& kv : o)
    if (kv.value().is_array()) {
      if (!swept.empty())
        r.fail(join_path(pm, kv.key()),
               "only one option may list several values; '" + swept + "' already does");
      swept = std::string(kv.key());
    }
  if (swept.empty()) {
    out.push_back({spec_of(r, m, o, pm), setting_text(o)});
    return;
  }
  const json::array& values = r.nonempty_array(o.at(swept), join_path(pm, swept));
  for (std::size_t i = 0; i < values.size(); ++i) {
    json::object one = o;
    one[swept] = values[i];
    // Errors name the element: methods[k].monte_carlo.samples[i].
    try {
      out.push_back({spec_of(r, m, one, pm), setting_text(one)});
    } catch (const InputError& err) {
      const std::string at = join_path(pm, swept);
      if (err.json_path() != at) throw;
      std::string msg = err.what();
      const std::string head = r.file() + ": " + at + ": ";
      if (msg.rfind(head, 0) == 0) msg = msg.substr(head.size());
      r.fail(index_path(at, i), msg);
    }
  }
}

std::vector<AccuracyPoint> read_points(const Reader& r, const json::value& v) {
  const std::string path = "points";
  const json::array& a = r.nonempty_array(v, path);
  if (a.size() > 1000)
    r.fail(path, "expected at most 1000 points, got " + std::to_string(a.size()));
  std::vector<AccuracyPoint> pts;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string p = index_path(path, i);
    AccuracyPoint pt;
    if (a[i].is_number()) {
      pt.speed = r.nonnegative(a[i], p);
    } else if (a[i].is_object()) {
      const json::object& o = a[i].get_object();
      r.check_keys(o, p, {"speed", "label"});
      pt.speed = r.nonnegative(r.required(o, p, "speed"), join_path(p, "speed"));
      if (const json::value* l = o.if_contains("label"))
        pt.label = r.string(*l, join_path(p, "label"));
    } else {
      r.expected(p, "a speed (rad/s) or {\"speed\": W, \"label\": \"...\"}", a[i], true);
    }
    for (std::size_t j = 0; j < pts.size(); ++j)
      if (pts[j].speed == pt.speed)
        r.fail(p, "speed " + format_number(pt.speed) + " is listed twice (first at " +
                      index_path(path, j) + ")");
    pts.push_back(pt);
  }
  return pts;
}

ReferenceOptions read_reference(const Reader& r, const json::value& v) {
  const std::string path = "reference";
  const json::object& o = r.object(v, path);
  r.check_keys(o, path, {"tolerance", "max_intervals", "max_evaluations"});
  ReferenceOptions ro;
  if (const json::value* t = o.if_contains("tolerance")) {
    ro.tolerance = r.number(*t, path + ".tolerance");
    if (!(ro.tolerance >= 1e-13 && ro.tolerance <= 1e-2))
      r.expected(path + ".tolerance", "a relative tolerance from 1e-13 to 0.01", *t);
  }
  if (const json::value* m = o.if_contains("max_intervals"))
    ro.max_intervals = static_cast<std::size_t>(
        r.integer(*m, path + ".max_intervals", 1, 100000, "an integer from 1 to 100000"));
  if (const json::value* m = o.if_contains("max_evaluations"))
    ro.max_evaluations = static_cast<double>(
        r.integer(*m, path + ".max_evaluations", 1, 100'000'000, "an integer from 1 to 100000000"));
  return ro;
}

}  // namespace

std::vector<AccuracySetting> default_accuracy_settings() {
  const Reader r("default accuracy settings");
  std::vector<AccuracySetting> s;
  auto add = [&](std::string_view name, json::object o) {
    if (const Method* m = find_method(name))
      s.push_back({spec_of(r, *m, o, std::string(name)), setting_text(o)});
  };
  for (std::int64_t n : {100, 1000, 10000, 100000})
    add("monte_carlo", {{"samples", n}, {"seed", 1}});
  for (std::int64_t n : {128, 1024, 8192, 65536})
    add("quasi_monte_carlo", {{"samples", n}, {"seed", 1}});
  for (std::int64_t l = 1; l <= 6; ++l) add("collocation", {{"level", l}, {"grid", "tensor"}});
  add("first_order", {});
  add("second_order", {});  // once the method table has it
  return s;
}

MethodSpec method_spec_from_json(std::string_view name, const json::object& options,
                                 const std::string& file, const std::string& path) {
  const Reader r(file);
  const std::string p = path.empty() ? std::string(name) : path;
  return spec_of(r, method_named(r, std::string(name), p), options, p);
}

void ReferenceOptions::validate() const {
  constexpr std::string_view o = "ReferenceOptions";
  detail::check_option(tolerance > 0 && tolerance < 1, o, "tolerance", tolerance,
                       "must be in (0, 1)");
  detail::check_option(max_intervals >= 1, o, "max_intervals", static_cast<double>(max_intervals),
                       "must be >= 1");
  detail::check_option(max_evaluations >= 1, o, "max_evaluations", max_evaluations, "must be >= 1");
}

AccuracyStudy load_accuracy_study(const std::filesystem::path& file,
                                  const ParametersOf& parameters_of) {
  // The kind is the caller's choice here: the reader checks it.
  return load_accuracy_study(StudyDocument{file, parse_object_file(file), {}}, parameters_of);
}

AccuracyStudy load_accuracy_study(const StudyDocument& document,
                                  const ParametersOf& parameters_of) {
  const Reader r(document.file.string());
  AccuracyStudy s;
  s.file = document.file;
  s.source = document.source;
  const json::object& doc = s.source;
  r.check_keys(doc, "",
               {"study", "description", "kind", "plugin", "model", "set", "case", "points", "modes",
                "quantities", "methods", "reference", "target_error"});
  for (std::string_view key : {"study", "kind", "plugin", "case", "points"})
    r.required(doc, "", key);
  const std::string kind = r.string(doc.at("kind"), "kind");
  if (kind != "accuracy") r.fail("kind", "expected 'accuracy', got " + in_quotes(kind));
  const ParameterSet params = read_header(r, s, parameters_of);
  s.tolerances = read_case(r, doc.at("case"), "case", params, s.parameters, {});
  s.points = read_points(r, doc.at("points"));
  s.modes = doc.contains("modes") ? read_modes(r, doc.at("modes")) : std::vector<int>{0};
  if (const json::value* q = doc.if_contains("quantities")) s.quantities = read_quantities(r, *q);
  if (const json::value* m = doc.if_contains("methods")) {
    const json::array& a = r.nonempty_array(*m, "methods");
    for (std::size_t i = 0; i < a.size(); ++i)
      read_entry(r, a[i], index_path("methods", i), s.settings);
    if (s.settings.size() > 200)
      r.fail("methods",
             "expected at most 200 settings in all, got " + std::to_string(s.settings.size()));
  } else {
    s.settings = default_accuracy_settings();
  }
  // The closed form gives only the damped frequency: its runs would measure nothing else.
  if (quantity_index(s.quantities, Quantity::frequency) == s.quantities.size())
    for (const AccuracySetting& a : s.settings)
      if (a.spec.method->frequency_only && doc.contains("methods"))
        r.fail("methods", "method '" + std::string(a.spec.name()) +
                              "' gives only the damped frequency: add \"frequency\" to "
                              "quantities or drop it");
  if (const json::value* v = doc.if_contains("reference")) s.reference = read_reference(r, *v);
  if (const json::value* v = doc.if_contains("target_error")) {
    s.target_error = r.number(*v, "target_error");
    if (!(s.target_error > 0 && s.target_error < 1))
      r.expected("target_error", "a share of the reference std above 0 and below 1 (0.01: 1 %)",
                 *v);
  }
  return s;
}

void check_accuracy_study(const AccuracyStudy& study, const Model& model) {
  const std::string file = study.file.string();
  const std::size_t dof =
      model.coordinates() - static_cast<std::size_t>(model.topology().constraints);
  for (std::size_t i = 0; i < study.modes.size(); ++i)
    if (static_cast<std::size_t>(study.modes[i]) >= dof)
      throw InputError(file, "modes[" + std::to_string(i) + "]",
                       "mode " + std::to_string(study.modes[i] + 1) + " does not exist: " +
                           model.name() + " has " + counted(dof, "degree") + " of freedom");
  const LatentSpace space(study.tolerances);
  for (const AccuracySetting& s : study.settings) {
    if (s.spec.name() == "collocation") {
      try {
        collocation_grid(space, s.spec.options_as<CollocationOptions>());
      } catch (const std::invalid_argument& e) {
        throw InputError(file, "methods",
                         std::string("collocation ") + s.setting + ": " + e.what());
      }
    }
    if (s.spec.method->needs.closed_form && !model.plugin().has_reference())
      throw InputError(file, "methods",
                       "method '" + std::string(s.spec.name()) +
                           "' needs the plugin's closed form; " + model.name() + " has none");
  }
}

}  // namespace spinvar
