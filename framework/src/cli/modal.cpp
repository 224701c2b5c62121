// spinvar modal: the equilibrium, eigenvalues, frequencies and sensitivities at one speed.
#include "spinvar/analysis/modal.hpp"

#include <cmath>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include "cli/command.hpp"
#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "spinvar/analysis/tracking.hpp"
#include "spinvar/common/errors.hpp"

namespace spinvar::cli {

namespace json = boost::json;

int modal(const std::vector<std::string>& args) {
  po::options_description opts(
      "spinvar modal PLUGIN --speed W [--model FILE] [--option NAME=N]... [--set NAME=VALUE]...\n"
      "              [--json]\n"
      "The stable equilibrium at W (followed from rest), its eigenvalues, frequencies, damping\n"
      "ratios and the frequency sensitivities to every design variable (rad/s per unit of the\n"
      "variable; frequency is the damped natural frequency Im(lambda), natural_frequency "
      "|lambda|)");
  opts.add_options()("help,h", "show this help")("plugin", po::value<std::string>()->required(),
                                                 "plugin name")(
      "speed", po::value<double>()->required(), "driving speed, rad/s")(
      "json", "print JSON instead of text");
  add_model_options(opts);
  const std::optional<po::variables_map> parsed = parse_command(args, opts, "plugin");
  if (!parsed) return 0;  // --help
  const po::variables_map& vm = *parsed;
  const PluginRegistry reg;
  const Chosen chosen = choose_model(reg, vm["plugin"].as<std::string>(), vm);
  const Model& model = *chosen.model;
  const double speed = read_speed(vm);
  const std::vector<double>& p = chosen.values;

  // The stable branch a spinning-up machine reaches.
  Workspace ws;
  const Equilibrium eq = equilibrium_at(model, ws, p, speed);
  const Linearisation lin = linearise(eq);
  const ModalResult modal = modal_analysis(lin);
  const std::vector<std::size_t> vars = model.parameters().design_variables();
  const Sensitivity sens = sensitivities(model, ws, p, speed, eq, lin, modal, vars);
  std::vector<double> out(model.output_names().size());
  if (eq.status != Status::no_equilibrium)
    model.outputs(p, std::span<const double>(eq.q.data(), eq.q.size()), out);

  // Only what is valid for each status: no equilibrium, no modes; a mode that does not
  // oscillate has no damped frequency and no frequency sensitivities; sensitivities only where
  // they were computed.
  const bool found = !without_equilibrium(eq.status);
  const bool analysed = found && modal.status == Status::ok;
  const bool have_sens = analysed && sens.status == Status::ok;
  auto oscillates = [](const Mode& m) {
    return m.status == Status::ok || m.status == Status::near_bifurcation;
  };
  if (vm.count("json")) {
    json::object o;
    o["speed"] = speed;
    o["status"] = std::string(to_string(eq.status));
    if (found) {
      json::object e;
      for (std::size_t i = 0; i < out.size(); ++i) e[model.output_names()[i]] = number(out[i]);
      o["equilibrium"] = e;
      o["stable"] = eq.stable;
    } else {
      o["equilibrium"] = nullptr;
    }
    if (found && !analysed) o["modal_status"] = std::string(to_string(modal.status));
    json::array ms;
    for (std::size_t j = 0; analysed && j < modal.modes.size(); ++j) {
      const Mode& m = modal.modes[j];
      json::object mo;
      mo["status"] = std::string(to_string(m.status));
      mo["eigenvalue"] = json::array{number(m.eigenvalue.real()), number(m.eigenvalue.imag())};
      const bool osc = oscillates(m);
      if (m.status == Status::overdamped)
        mo["eigenvalues"] = json::array{number(m.eigenvalue.real()), number(m.partner.real())};
      mo["frequency"] = osc ? number(m.frequency) : json::value(nullptr);
      mo["natural_frequency"] = osc ? number(m.natural_frequency) : json::value(nullptr);
      mo["damping_ratio"] =
          m.status == Status::unstable ? json::value(nullptr) : number(m.damping_ratio);
      // d frequency / d b (the damped natural frequency), and beside it the sensitivities of
      // the undamped natural frequency |lambda| and of the damping ratio: for oscillating
      // modes only.
      const auto row = static_cast<Eigen::Index>(j);
      if (osc && have_sens && sens.dfrequency.rows() > row) {
        json::object s, sn, sz;
        for (std::size_t k = 0; k < vars.size(); ++k) {
          const auto col = static_cast<Eigen::Index>(k);
          const std::string& name = model.parameters()[vars[k]].name;
          s[name] = number(sens.dfrequency(row, col));
          sn[name] = number(sens.dnatural(row, col));
          sz[name] = number(sens.ddamping(row, col));
        }
        mo["sensitivity"] = s;
        mo["natural_frequency_sensitivity"] = sn;
        mo["damping_ratio_sensitivity"] = sz;

      } else {
        mo["sensitivity"] = nullptr;
        mo["natural_frequency_sensitivity"] = nullptr;
        mo["damping_ratio_sensitivity"] = nullptr;
      }
      ms.push_back(mo);
    }
    o["modes"] = ms;
    // What the sensitivities are per: a unit of each variable.
    json::object units, per;
    for (std::size_t vk : vars) per[model.parameters()[vk].name] = model.parameters()[vk].unit;
    units["sensitivity"] = "rad/s per unit of the variable";
    units["natural_frequency_sensitivity"] = "rad/s per unit of the variable";
    units["damping_ratio_sensitivity"] = "1 per unit of the variable";
    units["variables"] = per;
    o["sensitivity_units"] = units;
    std::cout << json::serialize(o) << "\n";
  } else {
    std::cout << std::setprecision(10) << model.name() << " at " << speed
              << " rad/s: " << to_string(eq.status)
              << (eq.switched_branch ? " (after a branch switch)" : "") << "\n";
    if (!found) {
      std::cout << "no equilibrium found: no modes\n";
      return 3;
    }
    std::cout << "equilibrium (" << (eq.stable ? "stable" : "not stable") << "):";
    for (std::size_t i = 0; i < out.size(); ++i)
      std::cout << " " << model.output_names()[i] << " = " << out[i];
    std::cout << "\n";
    if (!analysed) std::cout << "modal analysis: " << to_string(modal.status) << "\n";
    for (std::size_t j = 0; analysed && j < modal.modes.size(); ++j) {
      const Mode& m = modal.modes[j];
      std::cout << "mode " << j + 1 << " [" << to_string(m.status) << "]: ";
      if (m.status == Status::overdamped) {
        std::cout << "real roots " << m.eigenvalue.real() << " and " << m.partner.real()
                  << ", damping ratio " << m.damping_ratio
                  << "; no damped frequency, so no frequency sensitivities\n";
        continue;
      }
      std::cout << "lambda = " << m.eigenvalue.real() << (m.eigenvalue.imag() < 0 ? " - " : " + ")
                << std::abs(m.eigenvalue.imag()) << "i";
      if (!oscillates(m)) {
        std::cout << "\n";
        continue;
      }
      std::cout << ", frequency " << m.frequency << " rad/s, damping ratio " << m.damping_ratio
                << "\n";
      const auto row = static_cast<Eigen::Index>(j);
      if (!have_sens || sens.dfrequency.rows() <= row) {
        std::cout << "  sensitivities: " << to_string(sens.status) << "\n";
        continue;
      }
      // Per unit of each variable; + 0.0 prints a zero as 0, not -0.
      std::cout << "  d frequency / d variable:";
      for (std::size_t k = 0; k < vars.size(); ++k) {
        const Parameter& par = model.parameters()[vars[k]];
        std::cout << (k ? ", " : " ") << par.name << " "
                  << sens.dfrequency(row, static_cast<Eigen::Index>(k)) + 0.0 << " rad/s per "
                  << par.unit;
      }
      std::cout << "\n";
    }
  }
  return without_equilibrium(eq.status) ? 3 : 0;
}

}  // namespace spinvar::cli
