#include "spinvar/study/design_study.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "spinvar/common/errors.hpp"
#include "spinvar/io/text_table.hpp"
#include "study/study_detail.hpp"

namespace spinvar {

using namespace detail;

namespace {

constexpr int max_continuation_steps = 10'000;

// "speeds": {...} or "speed": W, exactly one of them (when `required`).
std::vector<double> read_speed_set(const Reader& r, const json::object& o, const std::string& path,
                                   bool required) {
  const json::value* set = o.if_contains("speeds");
  const json::value* one = o.if_contains("speed");
  if (set && one) r.fail(path, "give either 'speeds' or 'speed', not both");
  if (set) return read_speeds(r, *set, join_path(path, "speeds"));
  if (one) return {r.nonnegative(*one, join_path(path, "speed"))};
  if (required) r.fail(path, "missing field 'speeds' (or 'speed')");
  return {};
}

int read_mode(const Reader& r, const json::object& o, const std::string& path) {
  const json::value* m = o.if_contains("mode");
  if (!m) return 0;
  return static_cast<int>(r.integer(*m, join_path(path, "mode"), 1, std::numeric_limits<int>::max(),
                                    "a positive integer (1-based)")) -
         1;
}

template <class E>
E read_enum(const Reader& r, const json::value& v, const std::string& path,
            const std::vector<std::pair<std::string, E>>& names) {
  const std::string s = r.string(v, path);
  std::vector<std::string> known;
  for (const auto& [name, e] : names) {
    if (name == s) return e;
    known.push_back(name);
  }
  r.fail(path,
         "expected one of " + join_list(known) + ", got " + in_quotes(s) + suggestion(s, known));
}

ObjectiveSpec read_objective(const Reader& r, const json::value& v, DesignKind kind,
                             DesignStudy& s) {
  const std::string path = "objective";
  const json::object& o = r.object(v, path);
  r.check_keys(o, path, {"minimise", "mode", "speeds", "speed"});
  ObjectiveSpec spec;
  std::vector<std::pair<std::string, ObjectiveKind>> names;
  if (kind == DesignKind::optimise)
    names = {{"max_std", ObjectiveKind::max_std},
             {"mean_std", ObjectiveKind::mean_std},
             {"std", ObjectiveKind::std},
             {"change", ObjectiveKind::change}};
  else
    names = {{"cost", ObjectiveKind::cost}};
  spec.kind = read_enum(r, r.required(o, path, "minimise"), path + ".minimise", names);
  spec.mode = read_mode(r, o, path);
  s.objective_mode_path = o.contains("mode") ? path + ".mode" : path;
  const bool with_speeds = spec.kind == ObjectiveKind::max_std ||
                           spec.kind == ObjectiveKind::mean_std || spec.kind == ObjectiveKind::std;
  if (!with_speeds) {
    for (std::string_view k : {"speeds", "speed", "mode"})
      if (o.contains(k))
        r.fail(join_path(path, k), "'" + std::string(to_string(spec.kind)) +
                                       "' depends on no speed or mode; remove '" + std::string(k) +
                                       "'");
    return spec;
  }
  if (spec.kind == ObjectiveKind::std) {
    if (o.contains("speeds")) r.fail(path + ".speeds", "'std' is at one speed: give 'speed': W");
    if (!o.contains("speed")) r.fail(path, "missing field 'speed' ('std' is at one speed)");
  }
  spec.speeds = read_speed_set(r, o, path, true);
  return spec;
}

ConstraintSpec read_constraint(const Reader& r, const json::value& v, const std::string& path,
                               DesignStudy& s) {
  const json::object& o = r.object(v, path);
  ConstraintSpec c;
  c.quantity = read_enum<QuantityKind>(r, r.required(o, path, "quantity"), path + ".quantity",
                                       {{"frequency", QuantityKind::frequency},
                                        {"natural_frequency", QuantityKind::natural_frequency},
                                        {"damping_ratio", QuantityKind::damping_ratio},
                                        {"std", QuantityKind::std},
                                        {"peak_std_speed", QuantityKind::peak_std_speed}});
  c.mode = read_mode(r, o, path);
  s.constraint_mode_paths.push_back(o.contains("mode") ? path + ".mode" : path);
  if (c.quantity == QuantityKind::peak_std_speed) {
    r.check_keys(o, path, {"quantity", "mode", "search", "outside", "margin"});
    c.search = read_speeds(r, r.required(o, path, "search"), path + ".search");
    const std::string pb = path + ".outside";
    const json::array& band = r.array(r.required(o, path, "outside"), pb);
    if (band.size() != 2)
      r.fail(pb, "expected [from, to], the operating band in rad/s, got an array of " +
                     std::to_string(band.size()));
    c.band_lo = r.nonnegative(band[0], index_path(pb, 0));
    c.band_hi = r.number(band[1], index_path(pb, 1));
    if (!(c.band_hi > c.band_lo))
      r.fail(index_path(pb, 1), "expected the band's upper end above its lower end (" +
                                    format_number(c.band_lo) + "), got " +
                                    format_number(c.band_hi));
    if (const json::value* m = o.if_contains("margin"))
      c.margin = r.nonnegative(*m, path + ".margin");
    const double lo = c.band_lo - c.margin, hi = c.band_hi + c.margin;
    if (std::none_of(c.search.begin(), c.search.end(),
                     [&](double w) { return w <= lo || w >= hi; }))
      r.fail(path + ".search", "no speed of the search range lies outside [" + format_number(lo) +
                                   ", " + format_number(hi) +
                                   "] (the band widened by the margin): the constraint could "
                                   "never hold");
    return c;
  }
  r.check_keys(o, path, {"quantity", "mode", "speeds", "speed", "min", "max", "within"});
  c.speeds = read_speed_set(r, o, path, true);
  if (const json::value* x = o.if_contains("min")) c.min = r.number(*x, path + ".min");
  if (const json::value* x = o.if_contains("max")) c.max = r.number(*x, path + ".max");
  if (const json::value* x = o.if_contains("within")) {
    if (c.min || c.max) r.fail(path + ".within", "give either 'within' or 'min'/'max', not both");
    const double w = r.nonnegative(*x, path + ".within");
    if (!(w > 0 && w < 1))
      r.expected(path + ".within", "a relative band in (0, 1) (0.1 means +-10 %)", *x);
    c.within = w;
  }
  if (!c.min && !c.max && !c.within) r.fail(path, "missing field 'min', 'max' or 'within'");
  if (c.min && c.max && *c.min > *c.max)
    r.fail(path + ".min",
           "min = " + format_number(*c.min) + " is above max = " + format_number(*c.max));
  return c;
}

OptimiserOptions read_optimiser(const Reader& r, const json::value& v) {
  const std::string path = "optimiser";
  const json::object& o = r.object(v, path);
  r.check_keys(o, path,
               {"algorithm", "starts", "seed", "max_evaluations", "xtol_rel", "ftol_rel",
                "max_seconds", "constraint_tolerance", "gradients", "difference_step"});
  OptimiserOptions opt;
  if (const json::value* a = o.if_contains("algorithm")) {
    opt.algorithm = r.string(*a, path + ".algorithm");
    if (!algorithm_info(opt.algorithm)) {
      const std::vector<std::string> known = supported_algorithms();
      r.fail(path + ".algorithm", "unknown algorithm " + in_quotes(opt.algorithm) +
                                      " (expected one of: " + join_list(known) + ")" +
                                      suggestion(opt.algorithm, known));
    }
  }
  if (const json::value* x = o.if_contains("starts"))
    opt.starts =
        static_cast<int>(r.integer(*x, path + ".starts", 1, 1000, "an integer from 1 to 1000"));
  if (const json::value* x = o.if_contains("seed")) opt.seed = r.seed(*x, path + ".seed");
  if (const json::value* x = o.if_contains("max_evaluations"))
    opt.max_evaluations = static_cast<int>(
        r.integer(*x, path + ".max_evaluations", 1, 10'000'000, "an integer from 1 to 10000000"));
  if (const json::value* x = o.if_contains("xtol_rel"))
    opt.xtol_rel = r.nonnegative(*x, path + ".xtol_rel");
  if (const json::value* x = o.if_contains("ftol_rel"))
    opt.ftol_rel = r.nonnegative(*x, path + ".ftol_rel");
  if (const json::value* x = o.if_contains("max_seconds"))
    opt.max_seconds = r.nonnegative(*x, path + ".max_seconds");
  if (const json::value* x = o.if_contains("gradients")) {
    const std::string g = r.string(*x, path + ".gradients");
    if (g == "exact")
      opt.gradients = GradientSource::exact;
    else if (g == "differences")
      opt.gradients = GradientSource::differences;
    else
      r.expected(path + ".gradients", "\"exact\" or \"differences\"", *x);
  }
  if (const json::value* x = o.if_contains("difference_step")) {
    opt.difference_step = r.number(*x, path + ".difference_step");
    if (!(opt.difference_step > 0 && opt.difference_step < 0.1))
      r.expected(path + ".difference_step", "a number in (0, 0.1)", *x);
  }
  if (const json::value* x = o.if_contains("constraint_tolerance")) {
    opt.constraint_tolerance = r.number(*x, path + ".constraint_tolerance");
    if (!(opt.constraint_tolerance > 0 && opt.constraint_tolerance < 1))
      r.expected(path + ".constraint_tolerance", "a number in (0, 1)", *x);
  }
  return opt;
}

MonteCarloCheck read_check(const Reader& r, const json::value& v) {
  const std::string path = "check";
  const json::object& o = r.object(v, path);
  r.check_keys(o, path, {"monte_carlo"});
  MonteCarloCheck c;
  const json::value* mc = o.if_contains("monte_carlo");
  if (!mc) return c;
  const std::string pm = path + ".monte_carlo";
  const json::object& m = r.object(*mc, pm);
  r.check_keys(m, pm, {"samples", "seed"});
  c.enabled = true;
  if (const json::value* x = m.if_contains("samples"))
    c.samples =
        static_cast<std::size_t>(r.integer(*x, pm + ".samples", 2, max_samples,
                                           "an integer from 2 to " + std::to_string(max_samples)));
  if (const json::value* x = m.if_contains("seed")) c.seed = r.seed(*x, pm + ".seed");
  return c;
}

std::string unit_of(const Parameter& p) { return p.unit.empty() ? "" : " " + p.unit; }

}  // namespace

DesignStudy load_design_study(const std::filesystem::path& file,
                              const ParametersOf& parameters_of) {
  // The kind is the caller's choice here: the reader checks it.
  return load_design_study(StudyDocument{file, parse_object_file(file), {}}, parameters_of);
}

DesignStudy load_design_study(const StudyDocument& document, const ParametersOf& parameters_of) {
  const Reader r(document.file.string());
  DesignStudy s;
  s.file = document.file;
  s.source = document.source;
  const json::object& doc = s.source;
  r.check_keys(doc, "",
               {"study", "description", "kind", "plugin", "model", "set", "case", "design",
                "allocate", "objective", "constraints", "optimiser", "check", "continuation_step"});
  for (std::string_view key : {"study", "kind", "plugin", "case"}) r.required(doc, "", key);
  const std::string kind = r.string(doc.at("kind"), "kind");
  DesignProblem& pr = s.problem;
  if (kind == "optimise")
    pr.kind = DesignKind::optimise;
  else if (kind == "allocate")
    pr.kind = DesignKind::allocate;
  else
    r.fail("kind", "expected 'optimise' or 'allocate', got " + in_quotes(kind) +
                       suggestion(kind, {"optimise", "allocate"}));
  const char* vars_key = pr.kind == DesignKind::optimise ? "design" : "allocate";
  const char* other_key = pr.kind == DesignKind::optimise ? "allocate" : "design";
  r.required(doc, "", vars_key);
  if (doc.contains(other_key))
    r.fail(other_key, "'" + std::string(other_key) + "' belongs to a study of kind '" +
                          (pr.kind == DesignKind::optimise ? "allocate" : "optimise") +
                          "'; this one is '" + kind + "'");
  if (pr.kind == DesignKind::optimise) r.required(doc, "", "objective");

  const ParameterSet params = read_header(r, s, parameters_of);
  pr.parameters = s.parameters;
  pr.tolerances = read_case(r, doc.at("case"), "case", params, pr.parameters, {});

  const std::vector<std::string> design = names_of(params, true);
  const json::object& vo = r.object(doc.at(vars_key), vars_key);
  if (vo.empty()) r.fail(vars_key, "expected at least one design variable, got {}");
  for (const auto& kv : vo) {
    const std::string name(kv.key());
    const std::string p = join_path(vars_key, name);
    const auto idx = params.find(name);
    if (!idx)
      r.fail(p, "unknown parameter " + in_quotes(name) +
                    " (design variables: " + join_list(design) + ")" + suggestion(name, design));
    const Parameter& param = params[*idx];
    if (!param.design)
      r.fail(p, "parameter " + in_quotes(name) +
                    " is not a design variable (design variables: " + join_list(design) + ")");
    const json::object& b = r.object(kv.value(), p);
    DesignVariable dv;
    dv.parameter = *idx;
    if (pr.kind == DesignKind::optimise)
      r.check_keys(b, p, {"min", "max"});
    else
      r.check_keys(b, p, {"min", "max", "weight"});
    dv.lower = r.number(r.required(b, p, "min"), p + ".min");
    dv.upper = r.number(r.required(b, p, "max"), p + ".max");
    if (!(dv.upper > dv.lower))
      r.fail(p + ".min",
             "min = " + format_number(dv.lower) + " is not below max = " + format_number(dv.upper));
    double start = 0.0;
    if (pr.kind == DesignKind::optimise) {
      const std::string u = unit_of(param);
      if (dv.lower < param.lower || dv.upper > param.upper)
        r.fail(p, "bounds [" + format_number(dv.lower) + ", " + format_number(dv.upper) + "]" + u +
                      " leave the valid range of " + name + ", [" + format_number(param.lower) +
                      ", " + format_number(param.upper) + "]" + u);
      start = pr.parameters[*idx];
      if (start < dv.lower || start > dv.upper)
        r.fail(p, "the nominal " + name + " = " + format_number(start) + u +
                      " lies outside its bounds [" + format_number(dv.lower) + ", " +
                      format_number(dv.upper) + "]" + u);
    } else {
      if (!(dv.lower > 0) || dv.upper > 1)
        r.fail(p, "bounds of a relative tolerance must lie in (0, 1], got [" +
                      format_number(dv.lower) + ", " + format_number(dv.upper) + "]");
      const auto& tols = pr.tolerances.tolerances;
      const auto it = std::find_if(tols.begin(), tols.end(),
                                   [&](const Tolerance& t) { return t.parameter == *idx; });
      if (it == tols.end())
        r.fail(p, "parameter " + in_quotes(name) +
                      " has no tolerance in 'case' (allocate chooses the tolerances the case "
                      "gives)");
      if (!(it->relative > 0))
        r.fail(p, "the tolerance of " + name +
                      " in 'case' is absolute; allocate chooses relative tolerances (give "
                      "'relative' in case.tolerances." +
                      name + ")");
      dv.tolerance = static_cast<std::size_t>(it - tols.begin());
      start = it->relative;
      if (start < dv.lower || start > dv.upper)
        r.fail(p, "the case's tolerance of " + name + ", " + format_number(start) +
                      ", lies outside its bounds [" + format_number(dv.lower) + ", " +
                      format_number(dv.upper) + "]");
      if (const json::value* w = b.if_contains("weight")) {
        dv.weight = r.number(*w, p + ".weight");
        if (!(dv.weight > 0)) r.expected(p + ".weight", "a positive weight", *w);
      }
      // The cost sum(weight / T) and the optimiser's logarithmic scale of T, max / min, must
      // stay finite over the bounds (a min of 1e-320 made the optimum's cost infinite).
      if (!std::isfinite(dv.weight / dv.lower) || !std::isfinite(dv.upper / dv.lower))
        r.fail(p + ".min", "a min of " + format_number(dv.lower) +
                               " makes weight / min = " + format_number(dv.weight / dv.lower) +
                               " or max / min = " + format_number(dv.upper / dv.lower) +
                               " overflow; give a larger min or a smaller weight");
    }
    pr.variables.push_back(dv);
  }
  if (pr.kind == DesignKind::allocate) {
    double cost = 0.0;  // the largest, at every min
    for (const DesignVariable& v : pr.variables) cost += v.weight / v.lower;
    if (!std::isfinite(cost))
      r.fail(vars_key, "the largest cost, sum(weight / min), overflows; give smaller weights");
  }

  if (const json::value* o = doc.if_contains("objective"))
    pr.objective = read_objective(r, *o, pr.kind, s);
  else
    pr.objective.kind = ObjectiveKind::cost;  // allocate's only objective
  if (const json::value* c = doc.if_contains("constraints")) {
    const json::array& a = r.array(*c, "constraints");
    for (std::size_t i = 0; i < a.size(); ++i)
      pr.constraints.push_back(read_constraint(r, a[i], index_path("constraints", i), s));
  }
  if (const json::value* o = doc.if_contains("optimiser")) pr.optimiser = read_optimiser(r, *o);
  const AlgorithmInfo alg = *algorithm_info(pr.optimiser.algorithm);
  const std::string pa =
      doc.contains("optimiser") && doc.at("optimiser").get_object().contains("algorithm")
          ? "optimiser.algorithm"
          : "optimiser";
  if (alg.gradient && !has_gradients(pr))
    r.fail(pa, "algorithm '" + pr.optimiser.algorithm +
                   "' needs gradients, and a peak_std_speed constraint has none (its speed "
                   "jumps where two peaks trade places); use a derivative-free algorithm "
                   "(LN_COBYLA, GN_ISRES)");
  if (!alg.constraints && !pr.constraints.empty())
    r.fail(pa, "algorithm '" + pr.optimiser.algorithm +
                   "' handles bounds only, and the study has constraints; use LD_SLSQP, LD_MMA, "
                   "LD_CCSAQ, LN_COBYLA or GN_ISRES");
  if (pr.kind == DesignKind::allocate && pr.constraints.empty())
    r.fail("constraints",
           "allocate needs at least one constraint (without one the cheapest "
           "tolerances are simply the widest)");
  if (const json::value* c = doc.if_contains("check")) s.check = read_check(r, *c);
  if (const json::value* c = doc.if_contains("continuation_step")) {
    pr.continuation_step = r.number(*c, "continuation_step");
    if (!(pr.continuation_step > 0 && pr.continuation_step <= 100))
      r.expected("continuation_step", "a speed step in (0, 100] rad/s", *c);
  }
  // Every analysis follows the path from rest in these steps, keeping each point: a path of
  // millions of points would run for hours and fill the memory before the first result.
  const std::vector<double> named = named_speeds(pr, true);
  const double steps = named.empty() ? 0.0 : named.back() / pr.continuation_step;
  if (steps > max_continuation_steps)
    r.fail("continuation_step",
           "expected at most " + std::to_string(max_continuation_steps) +
               " continuation steps from rest to the largest speed named, got " +
               format_number(std::ceil(steps)) + " (" + format_number(named.back()) +
               " rad/s in steps of " + format_number(pr.continuation_step) +
               " rad/s); raise continuation_step or lower the speeds");
  return s;
}

void check_design_study(const DesignStudy& s, const Model& model) {
  const int dof = static_cast<int>(model.coordinates()) - model.topology().constraints;
  auto check = [&](int mode, const std::string& path) {
    if (mode >= dof)
      throw InputError(s.file.string(), path,
                       "model '" + model.name() + "' has " + counted(dof, "mode") + ", got mode " +
                           std::to_string(mode + 1));
  };
  const ObjectiveKind k = s.problem.objective.kind;
  if (k == ObjectiveKind::max_std || k == ObjectiveKind::mean_std || k == ObjectiveKind::std)
    check(s.problem.objective.mode, s.objective_mode_path);
  for (std::size_t i = 0; i < s.problem.constraints.size(); ++i)
    check(s.problem.constraints[i].mode, s.constraint_mode_paths[i]);
}

}  // namespace spinvar
