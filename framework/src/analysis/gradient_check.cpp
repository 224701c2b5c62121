#include "spinvar/analysis/gradient_check.hpp"

#include <cmath>
#include <sstream>

#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/tracking.hpp"
#include "spinvar/analysis/sensitivity.hpp"

namespace spinvar {

GradientCheck check_gradients(const Model& model, std::span<const double> params, double speed,
                              double tolerance, const EquilibriumOptions& opt) {
  GradientCheck out;
  model.check_parameters(params);
  Workspace ws;
  const std::vector<double> p(params.begin(), params.end());
  const Equilibrium eq = equilibrium_at(model, ws, p, speed, opt);
  const Linearisation lin = linearise(eq);
  const ModalResult modal = modal_analysis(lin);
  out.status = eq.status != Status::ok ? eq.status : modal.status;
  if (out.status != Status::ok) return out;
  const std::vector<std::size_t> vars = model.parameters().design_variables();
  const Sensitivity s = sensitivities(model, ws, p, speed, eq, lin, modal, vars);
  std::ostringstream report;
  report.precision(6);
  for (std::size_t k = 0; k < vars.size(); ++k) {
    const std::size_t v = vars[k];
    const double h = p[v] != 0.0 ? 1e-6 * std::abs(p[v]) : 1e-9;
    std::vector<double> lo = p, hi = p;
    lo[v] -= h;
    hi[v] += h;
    const ModalResult a = modal_analysis(
        linearise(solve_equilibrium(model, ws, lo, speed, eq.q, opt, nullptr, &eq.multipliers)));
    const ModalResult b = modal_analysis(
        linearise(solve_equilibrium(model, ws, hi, speed, eq.q, opt, nullptr, &eq.multipliers)));
    if (a.modes.size() != modal.modes.size() || b.modes.size() != modal.modes.size()) {
      out.status = Status::failed;
      return out;
    }
    for (std::size_t j = 0; j < modal.modes.size(); ++j) {
      const auto jj = static_cast<Eigen::Index>(j), kk = static_cast<Eigen::Index>(k);
      const double fd_f = (b.modes[j].frequency - a.modes[j].frequency) / (2 * h);
      const double fd_z = (b.modes[j].damping_ratio - a.modes[j].damping_ratio) / (2 * h);
      const double ef = std::abs(s.dfrequency(jj, kk) - fd_f) / (1.0 + std::abs(fd_f));
      const double ez = std::abs(s.ddamping(jj, kk) - fd_z) / (1.0 + std::abs(fd_z));
      const std::string& name = model.parameters()[v].name;
      report << "mode " << j + 1 << " d/d" << name << ": frequency " << s.dfrequency(jj, kk)
             << " vs " << fd_f << ", damping ratio " << s.ddamping(jj, kk) << " vs " << fd_z
             << "\n";
      if (ef > out.max_error) {
        out.max_error = ef;
        out.worst = "mode " + std::to_string(j + 1) + ", dfrequency/d" + name;
      }
      if (ez > out.max_error) {
        out.max_error = ez;
        out.worst = "mode " + std::to_string(j + 1) + ", ddamping_ratio/d" + name;
      }
    }
  }
  out.report = report.str();
  out.ok = out.max_error <= tolerance;
  return out;
}

}  // namespace spinvar
