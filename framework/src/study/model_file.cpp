#include "spinvar/study/model_file.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/json_reader.hpp"
#include "spinvar/common/errors.hpp"

namespace spinvar {

using namespace detail;
namespace json = boost::json;
namespace fs = std::filesystem;

std::vector<std::string> detail::names_of(const ParameterSet& params, bool design_only) {
  std::vector<std::string> names;
  for (const auto& p : params.all())
    if (!design_only || p.design) names.push_back(p.name);
  return names;
}

void set_parameter(std::vector<double>& values, const ParameterSet& params, std::string_view name,
                   double value, const std::string& file, const std::string& json_path) {
  const auto idx = params.find(name);
  if (!idx) {
    const std::vector<std::string> known = names_of(params, false);
    throw InputError(file, json_path,
                     "unknown parameter " + in_quotes(name) + " (known: " + join_list(known) + ")" +
                         suggestion(name, known));
  }
  const Parameter& p = params[*idx];
  if (!std::isfinite(value))
    throw InputError(file, json_path,
                     "expected a finite number for " + p.name + ", got " + format_number(value));
  if (value < p.lower || value > p.upper) {
    const std::string unit = p.unit.empty() ? "" : " " + p.unit;
    throw InputError(file, json_path,
                     p.name + " = " + format_number(value) + unit + " must be within [" +
                         format_number(p.lower) + ", " + format_number(p.upper) + "]" + unit);
  }
  if (values.size() != params.size())
    throw std::invalid_argument("set_parameter: value vector does not match the parameter set");
  values[*idx] = value;
}

std::vector<double> detail::model_values(const boost::json::object& doc, const fs::path& file,
                                         const std::string& plugin, const ParameterSet& params) {
  const Reader r(file.string());
  r.check_keys(doc, "", {"plugin", "description", "options", "parameters"});
  const std::string p = r.nonempty_string(r.required(doc, "", "plugin"), "plugin");
  if (p != plugin)
    r.fail("plugin",
           "expected plugin " + in_quotes(plugin) + " (the study's plugin), got " + in_quotes(p));
  if (const json::value* d = doc.if_contains("description")) r.string(*d, "description");

  std::vector<double> values = params.nominal();
  const json::object& ps = r.object(r.required(doc, "", "parameters"), "parameters");
  for (const auto& kv : ps) {
    const std::string path = join_path("parameters", kv.key());
    set_parameter(values, params, kv.key(), r.number(kv.value(), path), r.file(), path);
  }
  return values;
}

OptionValues detail::model_options(const boost::json::object& doc, const fs::path& file) {
  const Reader r(file.string());
  OptionValues out;
  const json::value* o = doc.if_contains("options");
  if (!o) return out;
  for (const auto& kv : r.object(*o, "options")) {
    const std::string path = join_path("options", kv.key());
    const json::value& v = kv.value();
    const bool integral = v.is_int64() || v.is_uint64() ||
                          (v.is_double() && std::floor(v.get_double()) == v.get_double());
    if (!integral || std::abs(v.to_number<double>()) > 1e9) r.expected(path, "an integer", v, true);
    out[std::string(kv.key())] = static_cast<int>(v.to_number<double>());
  }
  return out;
}

std::vector<double> load_model_file(const std::filesystem::path& file, const std::string& plugin,
                                    const ParameterSet& params) {
  return model_values(parse_object_file(file), file, plugin, params);
}

OptionValues load_model_options(const std::filesystem::path& file) {
  return model_options(parse_object_file(file), file);
}

}  // namespace spinvar
