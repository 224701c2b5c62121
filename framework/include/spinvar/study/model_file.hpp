#pragma once
// Model files: a plugin's parameter set and options, as JSON (schema: studies/README.md), and
// the plugin's parameters that a reader checks them against.
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "spinvar/model/model.hpp"
#include "spinvar/model/parameters.hpp"

namespace boost::json {
class object;
}

namespace spinvar {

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

// Reads a model file {"plugin": "...", "description": "...", "options": {name: integer},
// "parameters": {name: value}} and returns the plugin's nominal values overridden by the file.
// Throws InputError.
std::vector<double> load_model_file(const std::filesystem::path& file, const std::string& plugin,
                                    const ParameterSet& params);

// Sets one parameter by name after checking it is known, finite and inside its range.
// `origin` names where the value came from (file and JSON path, or "--set") for the error.
void set_parameter(std::vector<double>& values, const ParameterSet& params, std::string_view name,
                   double value, const std::string& file, const std::string& json_path);

namespace detail {
// The two readers above on a model file already parsed (a study reads its model file once).
OptionValues model_options(const boost::json::object& doc, const std::filesystem::path& file);
std::vector<double> model_values(const boost::json::object& doc, const std::filesystem::path& file,
                                 const std::string& plugin, const ParameterSet& params);
// The names of a parameter set, or of its design variables only, for messages.
std::vector<std::string> names_of(const ParameterSet& params, bool design_only);
}  // namespace detail

}  // namespace spinvar
