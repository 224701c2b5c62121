// spinvar check: checks for plugin authors.
#include <iostream>
#include <optional>

#include "cli/command.hpp"
#include "spinvar/analysis/model_check.hpp"
#include "spinvar/common/errors.hpp"

namespace spinvar::cli {

int check(const std::vector<std::string>& args) {
  po::options_description opts(
      "spinvar check PLUGIN [--speed W] [--model FILE] [--option N=V]... [--set N=V]...\n"
      "Checks for plugin authors: parameters have units and bounds, the mechanism assembles,\n"
      "the mass matrix is symmetric positive definite, the equilibrium at W is found, and the\n"
      "autodiff sensitivities agree with central differences of the whole pipeline");
  opts.add_options()("help,h", "show this help")("plugin", po::value<std::string>()->required(),
                                                 "plugin name")(
      "speed", number_value(1.0), "driving speed, rad/s")("tolerance", number_value(1e-6),
                                                          "largest relative error accepted");
  add_model_options(opts);
  const std::optional<po::variables_map> parsed = parse_command(args, opts, "plugin");
  if (!parsed) return 0;  // --help
  const po::variables_map& vm = *parsed;
  const PluginRegistry reg;
  const Chosen chosen = choose_model(reg, vm["plugin"].as<std::string>(), vm);
  const double speed = read_speed(vm);
  const ModelCheck c =
      check_model(*chosen.model, chosen.values, speed, vm["tolerance"].as<double>());
  std::cout << chosen.model->name() << ":\n"
            << c.report() << (c.ok ? "all checks passed" : "FAILED") << "\n";
  return c.ok ? 0 : 1;
}

}  // namespace spinvar::cli
