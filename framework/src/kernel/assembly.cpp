#include "spinvar/kernel/assembly.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "spinvar/kernel/dynamics.hpp"
#include "spinvar/kernel/tangent.hpp"

namespace spinvar {
namespace {

// The closed loops assembled from the starting point: Gauss-Newton on Phi(q) = 0 with minimum
// norm steps. Throws naming the cut joint that misses most if they cannot be closed.
void check_loops(const Model& model, std::span<const double> p, Eigen::VectorXd& q) {
  const auto m = static_cast<Eigen::Index>(model.topology().constraints);
  if (m == 0) return;
  Workspace ws;
  Tangent t;
  const Eigen::VectorXd lambda = Eigen::VectorXd::Zero(m);
  constexpr int kIterations = 60;
  constexpr double kTolerance = 1e-10;  // m (a distance joint's miss), relative to 1 + |q|
  for (int it = 0; it < kIterations; ++it) {
    evaluate_tangent(model, ws, p, 0.0, q, lambda, false, t);
    if (!t.Phi.allFinite()) break;
    if (t.Phi.lpNorm<Eigen::Infinity>() <= kTolerance) return;
    const Eigen::VectorXd step = t.A.completeOrthogonalDecomposition().solve(t.Phi);
    if (!step.allFinite()) break;
    q -= step.cwiseMax(-0.5).cwiseMin(0.5);
  }
  const Mechanism<Value>& tm = model.mechanism_template();
  Eigen::Index worst = 0;
  t.Phi.cwiseAbs().maxCoeff(&worst);
  std::ostringstream miss;
  miss << std::abs(t.Phi(worst));
  throw std::invalid_argument(
      "closed loop cannot be assembled at the nominal parameters: cut joint '" +
      tm.cut_joints[static_cast<std::size_t>(worst)].name + "' still misses by " + miss.str() +
      " m after Gauss-Newton from the plugin's initial coordinates");
}

}  // namespace

Eigen::VectorXd check_assembly(const Model& model, std::span<const double> p) {
  Eigen::VectorXd q(static_cast<Eigen::Index>(model.coordinates()));
  model.initial_coordinates(p, std::span<double>(q.data(), static_cast<std::size_t>(q.size())));
  check_loops(model, p, q);
  Mechanism<double> m;
  build_mechanism(model, p, m);
  KinematicScratch<double> ks;
  std::vector<double> lengths(m.forces.size());
  spring_lengths(m, model.topology(),
                 std::span<const double>(q.data(), static_cast<std::size_t>(q.size())),
                 std::span<double>(lengths), ks);
  for (std::size_t i = 0; i < lengths.size(); ++i) {
    const double scale = 1.0 + m.forces[i].free_length;
    if (!(lengths[i] > 1e-12 * scale))
      throw std::invalid_argument("force '" + m.forces[i].name +
                                  "': its two points coincide at the starting configuration "
                                  "(a spring of zero length has no direction)");
  }
  return q;
}

Model assembled_model(std::shared_ptr<const ModelPlugin> plugin, const OptionValues& options) {
  Model model(std::move(plugin), options);
  try {
    check_assembly(model, model.parameters().nominal());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("plugin '" + model.name() + "': " + e.what());
  }
  return model;
}

}  // namespace spinvar
