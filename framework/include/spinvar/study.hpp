#pragma once
// A study file, read and validated in full before anything runs (schema: studies/README.md).
#include <boost/json.hpp>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "spinvar/method.hpp"
#include "spinvar/parameters.hpp"
#include "spinvar/results.hpp"
#include "spinvar/uncertainty.hpp"

namespace spinvar {

struct Study {
  std::filesystem::path file;      // the study file as given
  std::string name;                // "study"
  std::string description;         // optional "description"
  std::string plugin;              // "plugin"
  std::filesystem::path model;     // "model" resolved against the study's folder; empty if absent
  OptionValues options;            // the model file's "options" (structural, fix the parameters)
  std::vector<double> parameters;  // plugin nominal, then the model file, then "set"
  std::vector<double> speeds;      // rad/s, non-negative, strictly increasing
  std::vector<int> modes;          // 1-based mode numbers
  std::vector<ToleranceCase> cases;
  std::vector<MethodSpec> methods;   // "methods", each read by its entry of methods()
  std::optional<PaperTiming> paper;  // optional "paper": the reference timings to compare with
  boost::json::object source;        // the study as read
};

// Returns the parameters of a plugin by name, built with the given options (a model file's
// "options"); throws InputError if there is no such plugin, std::invalid_argument for options
// it does not declare or outside their ranges. Made from a function of the plugin name alone
// (options ignored) or of the name and the options.
class ParametersOf {
 public:
  using Full = std::function<ParameterSet(const std::string&, const OptionValues&)>;
  ParametersOf() = default;
  template <class F>
  requires std::is_invocable_r_v<ParameterSet, F, const std::string&, const OptionValues&>
  ParametersOf(F f) : f_(std::move(f)) {}  // NOLINT: implicit, like std::function
  template <class F>
  requires(std::is_invocable_r_v<ParameterSet, F, const std::string&> &&
           !std::is_invocable_r_v<ParameterSet, F, const std::string&, const OptionValues&>)
      ParametersOf(F f)  // NOLINT
      : f_([f = std::move(f)](const std::string& plugin, const OptionValues&) {
          return f(plugin);
        }) {}
  ParameterSet operator()(const std::string& plugin, const OptionValues& options = {}) const {
    return f_(plugin, options);
  }

 private:
  Full f_;
};

// The "options" of a model file (empty if it has none): integers by name. Throws InputError.
OptionValues load_model_options(const std::filesystem::path& file);

// Reads and validates a study. Throws InputError naming the file, the JSON path and the
// problem (unknown key, missing field, wrong type, bad value, unknown plugin or parameter).
Study load_study(const std::filesystem::path& file, const ParametersOf& parameters_of);

// Reads a model file {"plugin": "...", "description": "...", "options": {name: integer},
// "parameters": {name: value}} and returns the plugin's nominal values overridden by the file.
// Throws InputError.
std::vector<double> load_model_file(const std::filesystem::path& file, const std::string& plugin,
                                    const ParameterSet& params);

// Sets one parameter by name after checking it is known, finite and inside its range.
// `origin` names where the value came from (file and JSON path, or "--set") for the error.
void set_parameter(std::vector<double>& values, const ParameterSet& params, std::string_view name,
                   double value, const std::string& file, const std::string& json_path);

}  // namespace spinvar
