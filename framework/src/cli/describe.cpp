// spinvar describe: the parameters, units and design variables of a plugin.
#include <iomanip>
#include <iostream>
#include <optional>

#include "cli/command.hpp"
#include "spinvar/common/errors.hpp"

namespace spinvar::cli {

int describe(const std::vector<std::string>& args) {
  po::options_description opts("spinvar describe PLUGIN: parameters, units, design variables");
  opts.add_options()("help,h", "show this help")("plugin", po::value<std::string>()->required(),
                                                 "plugin name");
  add_model_options(opts);
  const std::optional<po::variables_map> parsed = parse_command(args, opts, "plugin");
  if (!parsed) return 0;  // --help
  const po::variables_map& vm = *parsed;
  const PluginRegistry reg;
  const Chosen chosen = choose_model(reg, vm["plugin"].as<std::string>(), vm);
  const Model& model = *chosen.model;
  std::cout << model.name() << ": " << model.plugin().description() << "\n\n";
  if (!model.plugin().options().empty()) {
    std::cout << "options:\n";
    for (const OptionSpec& o : model.plugin().options())
      std::cout << "  " << std::left << std::setw(14) << o.name << std::setw(6)
                << model.options().at(o.name) << "[" << o.lower << ", " << o.upper << "]  "
                << o.description << "\n";
    std::cout << "\n";
  }
  std::cout << std::left << std::setw(16) << "parameter" << std::setw(10) << "unit" << std::setw(12)
            << "nominal" << std::setw(24) << "range" << std::setw(8) << "design"
            << "description\n";
  for (const Parameter& p : model.parameters().all()) {
    std::ostringstream range;
    range << "[" << p.lower << ", " << p.upper << "]";
    std::cout << std::setw(16) << p.name << std::setw(10) << p.unit << std::setw(12) << p.nominal
              << std::setw(24) << range.str() << std::setw(8) << (p.design ? "yes" : "no")
              << p.description << "\n";
  }
  // A coordinate is named after the body its joint moves; outputs the plugin computes from them
  // have names of their own, and are listed apart only then.
  const std::vector<std::string>& names = model.topology().coordinate_names;
  const std::vector<std::string>& units = model.coordinate_units();
  const bool outputs_are_coordinates = model.output_names() == names;
  std::cout << (outputs_are_coordinates ? "\ncoordinates (the outputs):" : "\ncoordinates:");
  for (std::size_t k = 0; k < names.size(); ++k)
    std::cout << (k ? ", " : " ") << names[k] << " (" << units[k] << ")";
  if (!outputs_are_coordinates) {
    std::cout << "\noutputs (computed by the plugin from the coordinates):";
    const std::vector<std::string>& out_units = model.output_units();
    for (std::size_t k = 0; k < model.output_names().size(); ++k)
      std::cout << (k ? ", " : " ") << model.output_names()[k]
                << (out_units[k].empty() ? "" : " (" + out_units[k] + ")");
  }
  std::cout << "\nclosed-form reference: " << (model.plugin().has_reference() ? "yes" : "no")
            << "\n";
  return 0;
}

}  // namespace spinvar::cli
