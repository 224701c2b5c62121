#include "study/study_detail.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <system_error>

#include "spinvar/common/errors.hpp"

namespace spinvar::detail {

namespace json = boost::json;
namespace fs = std::filesystem;

std::vector<double> read_speeds(const Reader& r, const json::value& v, const std::string& path) {
  const json::object& o = r.object(v, path);
  r.check_keys(o, path, {"from", "to", "count", "values"});
  const bool has_values = o.contains("values");
  const bool has_range = o.contains("from") || o.contains("to") || o.contains("count");
  if (has_values && has_range)
    r.fail(path, "give either 'values' or 'from', 'to' and 'count', not both");
  if (!has_values && !has_range)
    r.fail(path, "missing field 'values' (or 'from', 'to' and 'count')");

  std::vector<double> speeds;
  if (has_values) {
    const json::array& a = r.nonempty_array(o.at("values"), path + ".values");
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string p = index_path(path + ".values", i);
      const double w = r.nonnegative(a[i], p);
      if (!speeds.empty() && w <= speeds.back())
        r.fail(p, "expected a speed greater than the previous one (" +
                      format_number(speeds.back()) + "), got " + value_text(a[i]) +
                      "; values must be strictly increasing");
      speeds.push_back(w);
    }
    return speeds;
  }

  const double from = r.nonnegative(r.required(o, path, "from"), path + ".from");
  const json::value& to_v = r.required(o, path, "to");
  const double to = r.number(to_v, path + ".to");
  if (!(to > from))
    r.fail(path + ".to", "expected a speed greater than 'from' (" + format_number(from) +
                             "), got " + value_text(to_v) +
                             "; for a single speed use {\"values\": [w]}");
  const auto count = r.integer(r.required(o, path, "count"), path + ".count", 2, max_speed_count,
                               "an integer from 2 to " + std::to_string(max_speed_count));
  speeds.reserve(static_cast<std::size_t>(count));
  for (std::int64_t i = 0; i < count; ++i)
    speeds.push_back(from + (to - from) * static_cast<double>(i) / static_cast<double>(count - 1));
  speeds.back() = to;  // exactly the end point, whatever the rounding
  for (std::size_t i = 1; i < speeds.size(); ++i)
    if (!(speeds[i] > speeds[i - 1]))
      r.fail(path + ".count", "too many speeds for the range: neighbours round to the same value");
  return speeds;
}

std::vector<int> read_modes(const Reader& r, const json::value& v) {
  const std::string path = "modes";
  const json::array& a = r.nonempty_array(v, path);
  std::vector<int> modes;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string p = index_path(path, i);
    const int m = static_cast<int>(
        r.integer(a[i], p, 1, std::numeric_limits<int>::max(), "a positive integer (1-based)"));
    const auto it = std::find(modes.begin(), modes.end(), m);
    if (it != modes.end())
      r.fail(p, "mode " + std::to_string(m) + " is listed twice (first at " +
                    index_path(path, static_cast<std::size_t>(it - modes.begin())) + ")");
    modes.push_back(m);
  }
  for (int& m : modes) --m;  // 0-based from here on
  return modes;
}

std::vector<Quantity> read_quantities(const Reader& r, const json::value& v) {
  const std::string path = "quantities";
  const json::array& a = r.nonempty_array(v, path);
  std::vector<std::string> names;
  for (const QuantityNames& n : quantity_names) names.emplace_back(n.name);
  std::vector<Quantity> out;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string p = index_path(path, i);
    const std::string name = r.string(a[i], p);
    const std::optional<Quantity> q = quantity_named(name);
    if (!q)
      r.fail(p, "unknown quantity " + in_quotes(name) + " (expected one of: " + join_list(names) +
                    ")" + suggestion(name, names));
    const std::size_t k = quantity_index(out, *q);
    if (k < out.size())
      r.fail(p, "quantity " + in_quotes(name) + " is listed twice (first at " +
                    index_path(path, k) + ")");
    out.push_back(*q);
  }
  return out;
}

Tolerance read_tolerance(const Reader& r, const json::value& v, const std::string& path,
                         std::size_t index, const Parameter& param, double value) {
  const json::object& o = r.object(v, path);
  r.check_keys(o, path, {"relative", "absolute", "distribution"});
  const json::value* rel = o.if_contains("relative");
  const json::value* abs = o.if_contains("absolute");
  if (rel && abs) r.fail(path, "give either 'relative' or 'absolute', not both");
  if (!rel && !abs) r.fail(path, "missing field 'relative' or 'absolute'");

  Tolerance t;
  t.parameter = index;
  if (rel) {
    const std::string p = path + ".relative";
    const double f = r.nonnegative(*rel, p);
    // A percentage given as a fraction's place (5 for 5 %) is the likely mistake above 1.
    if (f > 1) r.expected(p, "a fraction of the nominal in [0, 1] (0.05 means 5 %)", *rel);
    if (value == 0 && f > 0)
      r.fail(p, "a relative tolerance of " + param.name +
                    ", whose value is 0, would be 0; give 'absolute' instead");
    t.half_width = f * std::fabs(value);
    t.relative = f;
  } else {
    t.half_width = r.nonnegative(*abs, path + ".absolute");
  }
  // A design outside the plugin's range cannot be evaluated: a band that leaves it would make
  // a share of the samples fail for a reason that is not the mechanism's.
  const double lo = value - t.half_width, hi = value + t.half_width;
  if (lo < param.lower || hi > param.upper)
    r.fail(path, "the tolerance band [" + format_number(lo) + ", " + format_number(hi) + "] of " +
                     param.name + " leaves its valid range [" + format_number(param.lower) + ", " +
                     format_number(param.upper) +
                     "]: designs outside it cannot be evaluated; narrow the tolerance");
  if (const json::value* d = o.if_contains("distribution")) {
    const std::string p = path + ".distribution";
    const std::string s = r.string(*d, p);
    if (s == "normal")
      t.distribution = Distribution::normal;
    else if (s == "uniform")
      t.distribution = Distribution::uniform;
    else
      r.fail(p, "expected 'normal' or 'uniform', got " + in_quotes(s) +
                    suggestion(s, {"normal", "uniform"}));
  }
  return t;
}

std::vector<Correlation> read_correlations(const Reader& r, const json::value& v,
                                           const std::string& path, const ToleranceCase& c,
                                           const ParameterSet& params) {
  std::vector<std::string> toleranced;
  for (const auto& t : c.tolerances) toleranced.push_back(params[t.parameter].name);

  const json::array& a = r.array(v, path);
  std::vector<Correlation> out;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string p = index_path(path, i);
    const json::array& e = r.array(a[i], p);
    if (e.size() != 3)
      r.fail(p, "expected [name, name, rho], got an array of " + std::to_string(e.size()));
    std::size_t pos[2] = {0, 0};
    for (std::size_t k = 0; k < 2; ++k) {
      const std::string pk = index_path(p, k);
      const std::string name = r.string(e[k], pk);
      const auto it = std::find(toleranced.begin(), toleranced.end(), name);
      if (it == toleranced.end()) {
        // Suggesting a near name only helps for a typo, not for a real but untoleranced one.
        if (params.find(name))
          r.fail(pk, "parameter " + in_quotes(name) +
                         " has no tolerance in this case (toleranced: " + join_list(toleranced) +
                         ")");
        r.fail(pk, "unknown parameter " + in_quotes(name) + " (toleranced in this case: " +
                       join_list(toleranced) + ")" + suggestion(name, toleranced));
      }
      pos[k] = static_cast<std::size_t>(it - toleranced.begin());
    }
    if (pos[0] == pos[1])
      r.fail(index_path(p, 1), "a parameter cannot be correlated with itself, got " +
                                   in_quotes(toleranced[pos[0]]) + " twice");
    const std::string pr = index_path(p, 2);
    const double rho = r.number(e[2], pr);
    if (rho < -1 || rho > 1) r.expected(pr, "a correlation in [-1, 1]", e[2]);
    for (std::size_t j = 0; j < out.size(); ++j)
      if ((out[j].a == pos[0] && out[j].b == pos[1]) || (out[j].a == pos[1] && out[j].b == pos[0]))
        r.fail(p, "the pair (" + toleranced[pos[0]] + ", " + toleranced[pos[1]] +
                      ") is already correlated at " + index_path(path, j));
    out.push_back({pos[0], pos[1], rho});
  }

  // Pairwise valid coefficients can still be jointly impossible (a, b, c with rho -0.9 each).
  const auto n = static_cast<Eigen::Index>(c.tolerances.size());
  Eigen::MatrixXd rho = Eigen::MatrixXd::Identity(n, n);
  for (const auto& k : out) {
    rho(static_cast<Eigen::Index>(k.a), static_cast<Eigen::Index>(k.b)) = k.rho;
    rho(static_cast<Eigen::Index>(k.b), static_cast<Eigen::Index>(k.a)) = k.rho;
  }
  const double smallest =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(rho, Eigen::EigenvaluesOnly)
          .eigenvalues()
          .minCoeff();
  if (smallest < -1e-12)
    r.fail(path,
           "the correlations together are not a valid correlation matrix (not positive "
           "semi-definite: smallest eigenvalue " +
               format_number(smallest) + ")");
  return out;
}

bool valid_case_name_char(char ch) {
  // Case names land unquoted in CSV columns.
  return static_cast<unsigned char>(ch) >= 0x20 && ch != 0x7f && ch != ',' && ch != '"';
}

ToleranceCase read_case(const Reader& r, const json::value& v, const std::string& p,
                        const ParameterSet& params, const std::vector<double>& values,
                        const std::vector<ToleranceCase>& earlier) {
  const std::vector<std::string> design = names_of(params, true);
  const json::object& o = r.object(v, p);
  r.check_keys(o, p, {"name", "tolerances", "correlations"});

  ToleranceCase c;
  c.name = r.nonempty_string(r.required(o, p, "name"), p + ".name");
  if (!std::all_of(c.name.begin(), c.name.end(), valid_case_name_char))
    r.fail(p + ".name",
           "expected a name without commas, double quotes or control characters, got " +
               in_quotes(c.name));
  for (std::size_t j = 0; j < earlier.size(); ++j)
    if (earlier[j].name == c.name)
      r.fail(p + ".name", "case name " + in_quotes(c.name) + " is used twice (first at " +
                              index_path("cases", j) + ")");

  const std::string pt = p + ".tolerances";
  const json::object& tol = r.object(r.required(o, p, "tolerances"), pt);
  if (tol.empty()) r.fail(pt, "expected at least one tolerance, got {} (nothing would vary)");
  for (const auto& kv : tol) {
    const std::string name(kv.key());
    const std::string pp = join_path(pt, name);
    const auto idx = params.find(name);
    if (!idx)
      r.fail(pp, "unknown parameter " + in_quotes(name) +
                     " (design variables: " + join_list(design) + ")" + suggestion(name, design));
    const Parameter& param = params[*idx];
    if (!param.design)
      r.fail(pp, "parameter " + in_quotes(name) +
                     " is not a design variable and cannot carry a tolerance (design variables: " +
                     join_list(design) + ")");
    c.tolerances.push_back(read_tolerance(r, kv.value(), pp, *idx, param, values[*idx]));
  }
  if (const json::value* corr = o.if_contains("correlations"))
    c.correlations = read_correlations(r, *corr, p + ".correlations", c, params);
  return c;
}

bool valid_study_name(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char ch) {
    return (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') ||
           ch == '_' || ch == '-';
  });
}

ParameterSet read_header(const Reader& r, StudyHeader& h, const ParametersOf& parameters_of) {
  const json::object& doc = h.source;
  const fs::path& file = h.file;
  ParameterSet params;
  h.name = r.string(r.required(doc, "", "study"), "study");
  if (!valid_study_name(h.name))
    r.fail("study",
           "expected a name of letters, digits, '_' or '-' (it names the output files), "
           "got " +
               in_quotes(h.name));
  if (const json::value* d = doc.if_contains("description"))
    h.description = r.string(*d, "description");

  h.plugin = r.nonempty_string(r.required(doc, "", "plugin"), "plugin");
  // The model file's options fix the plugin's parameter list: read them first.
  // (A missing model file is reported after the plugin, in schema order.)
  const json::value* model_field = doc.if_contains("model");
  bool model_found = false;
  json::object model_doc;  // parsed once, for its options and then its values
  if (model_field) {
    const std::string rel = r.nonempty_string(*model_field, "model");
    h.model = file.parent_path() / rel;
    std::error_code ec;
    model_found = fs::is_regular_file(h.model, ec);
    if (model_found) {
      model_doc = parse_object_file(h.model);
      h.options = model_options(model_doc, h.model);
    }
  }
  try {
    params = parameters_of(h.plugin, h.options);
  } catch (const InputError& e) {
    if (e.file() == r.file() && !e.json_path().empty()) throw;
    throw InputError(r.file(), "plugin", e.what());
  } catch (const std::invalid_argument& e) {
    throw InputError(h.model.string(), "options", e.what());
  }

  h.parameters = params.nominal();
  if (model_field) {
    std::error_code ec;
    if (!model_found)
      r.fail("model", "model file " + in_quotes(h.model.string(), std::string::npos) +
                          (fs::exists(h.model, ec) ? " is not a regular file" : " not found") +
                          " (the path is relative to the study's folder)");
    h.parameters = model_values(model_doc, h.model, h.plugin, params);
  }
  if (const json::value* set = doc.if_contains("set")) {
    const json::object& o = r.object(*set, "set");
    for (const auto& kv : o) {
      const std::string path = join_path("set", kv.key());
      set_parameter(h.parameters, params, kv.key(), r.number(kv.value(), path), r.file(), path);
    }
  }
  return params;
}

}  // namespace spinvar::detail
