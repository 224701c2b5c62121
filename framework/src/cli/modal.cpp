// spinvar modal: the equilibrium, eigenvalues, frequencies and sensitivities at one speed.
#include "spinvar/analysis/modal.hpp"

#include <cmath>
#include <iomanip>
#include <iostream>
#include <optional>
#include <span>
#include <sstream>

#include "cli/command.hpp"
#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "spinvar/analysis/tracking.hpp"
#include "spinvar/common/errors.hpp"

namespace spinvar::cli {

namespace json = boost::json;

namespace {

// A value this far below the largest of its group is rounding noise (the damped frequency's
// 1e-15 sensitivity to a height that cancels out) and is shown as 0.
constexpr double kNoise = 1e-12;

double largest(std::span<const double> xs) {
  double m = 0.0;
  for (const double x : xs)
    if (std::isfinite(x)) m = std::max(m, std::abs(x));
  return m;
}

// Values at `digits` significant digits, noise beside the largest of their group as 0, and no
// -0.
struct Shown {
  int digits;
  std::string operator()(double x, double scale = 0.0) const {
    if (std::isfinite(x) && std::abs(x) <= kNoise * scale) x = 0.0;
    std::ostringstream s;
    s << std::setprecision(digits) << x + 0.0;
    return s.str();
  }
  // "a = 1 rad, b = 2 m": one group; a value without a known unit goes without.
  std::string list(const std::vector<std::string>& names, const std::vector<double>& values,
                   const std::vector<std::string>& units) const {
    const double scale = largest(values);
    std::string s;
    for (std::size_t i = 0; i < values.size(); ++i) {
      s += (i ? ", " : "") + names[i] + " = " + (*this)(values[i], scale);
      if (!units[i].empty()) s += " " + units[i];
    }
    return s;
  }
};

}  // namespace

int modal(const std::vector<std::string>& args) {
  po::options_description opts(
      "spinvar modal PLUGIN --speed W [--model FILE] [--option NAME=N]... [--set NAME=VALUE]...\n"
      "              [--digits N] [--json]\n"
      "The stable equilibrium at W (followed from rest), its eigenvalues, frequencies, damping\n"
      "ratios and the frequency sensitivities to every design variable (rad/s per unit of the\n"
      "variable; frequency is the damped natural frequency Im(lambda), natural_frequency "
      "|lambda|)");
  opts.add_options()("help,h", "show this help")("plugin", po::value<std::string>()->required(),
                                                 "plugin name")(
      "speed", po::value<double>()->required(), "driving speed, rad/s")(
      "digits", po::value<int>()->default_value(7), "significant digits of the text, 1 to 17")(
      "json", "print JSON instead of text");
  add_model_options(opts);
  const std::optional<po::variables_map> parsed = parse_command(args, opts, "plugin");
  if (!parsed) return 0;  // --help
  const po::variables_map& vm = *parsed;
  const PluginRegistry reg;
  const Chosen chosen = choose_model(reg, vm["plugin"].as<std::string>(), vm);
  const Model& model = *chosen.model;
  const double speed = read_speed(vm);
  // 17 digits reproduce any double; beyond, the stream would print noise.
  if (const int d = vm["digits"].as<int>(); d < 1 || d > 17)
    throw InputError("", "--digits", "expected an integer from 1 to 17, got " + std::to_string(d));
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
    const int digits = vm["digits"].as<int>();
    const std::vector<std::string>& coord_units = model.coordinate_units();
    const bool outputs_are_coordinates = model.output_names() == model.topology().coordinate_names;
    const Shown shown{digits};
    std::cout << model.name() << " at " << shown(speed) << " rad/s: " << to_string(eq.status)
              << (eq.switched_branch ? " (after a branch switch)" : "") << "\n";
    if (!found) {
      std::cout << "no equilibrium found: no modes\n";
      return 3;
    }
    const std::vector<double> q(eq.q.data(), eq.q.data() + eq.q.size());
    std::cout << "equilibrium (" << (eq.stable ? "stable" : "not stable")
              << "): " << shown.list(model.topology().coordinate_names, q, coord_units) << "\n";
    if (!outputs_are_coordinates)
      std::cout << "outputs: " << shown.list(model.output_names(), out, model.output_units())
                << "\n";
    if (!analysed) std::cout << "modal analysis: " << to_string(modal.status) << "\n";
    for (std::size_t j = 0; analysed && j < modal.modes.size(); ++j) {
      const Mode& m = modal.modes[j];
      std::cout << "mode " << j + 1 << " [" << to_string(m.status) << "]: ";
      // The damping ratio is measured against 1, its critical value.
      const std::string zeta = shown(m.damping_ratio, 1.0);
      if (m.status == Status::overdamped) {
        const double roots = std::max(std::abs(m.eigenvalue.real()), std::abs(m.partner.real()));
        std::cout << "real roots " << shown(m.eigenvalue.real(), roots) << " and "
                  << shown(m.partner.real(), roots) << " 1/s, damping ratio " << zeta
                  << "; no damped frequency, so no frequency sensitivities\n";
        continue;
      }
      const double size = std::abs(m.eigenvalue);
      std::cout << "lambda = " << shown(m.eigenvalue.real(), size)
                << (m.eigenvalue.imag() < 0 ? " - " : " + ")
                << shown(std::abs(m.eigenvalue.imag()), size) << "i 1/s";
      if (!oscillates(m)) {
        std::cout << "\n";
        continue;
      }
      const double fastest = std::max(m.frequency, m.natural_frequency);
      std::cout << ", damped frequency " << shown(m.frequency, fastest)
                << " rad/s, natural frequency " << shown(m.natural_frequency, fastest)
                << " rad/s, damping ratio " << zeta << "\n";
      const auto row = static_cast<Eigen::Index>(j);
      if (!have_sens || sens.dfrequency.rows() <= row) {
        std::cout << "  sensitivities: " << to_string(sens.status) << "\n";
        continue;
      }
      // Per unit of each variable.
      std::vector<double> d(vars.size());
      for (std::size_t k = 0; k < vars.size(); ++k)
        d[k] = sens.dfrequency(row, static_cast<Eigen::Index>(k));
      const double scale = largest(d);
      std::cout << "  d frequency / d variable:";
      for (std::size_t k = 0; k < vars.size(); ++k) {
        const Parameter& par = model.parameters()[vars[k]];
        std::cout << (k ? ", " : " ") << par.name << " " << shown(d[k], scale) << " rad/s per "
                  << par.unit;
      }
      std::cout << "\n";
    }
  }
  return without_equilibrium(eq.status) ? 3 : 0;
}

}  // namespace spinvar::cli
