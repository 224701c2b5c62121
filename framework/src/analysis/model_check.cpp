#include "spinvar/analysis/model_check.hpp"

#include <cmath>
#include <sstream>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/gradient_check.hpp"
#include "spinvar/analysis/tracking.hpp"
#include "spinvar/io/text_table.hpp"
#include "spinvar/kernel/assembly.hpp"
#include "spinvar/kernel/reduction.hpp"
#include "spinvar/kernel/tangent.hpp"

namespace spinvar {
namespace {

CheckItem parameters_item(const Model& model) {
  CheckItem it{"parameters have units and valid bounds", true, ""};
  std::string bad;
  for (const Parameter& p : model.parameters().all()) {
    std::string why;
    if (p.unit.empty())
      why = "no unit (use \"1\" for a dimensionless one)";
    else if (!std::isfinite(p.lower) || !std::isfinite(p.upper))
      why = "an infinite bound";
    else if (p.design && !(p.lower < p.upper))
      why = "an empty range for a design variable";
    if (!why.empty()) bad += (bad.empty() ? "" : "; ") + p.name + ": " + why;
  }
  it.passed = bad.empty();
  it.detail = it.passed ? counted(model.parameters().size(), "parameter") : bad;
  return it;
}

}  // namespace

std::string ModelCheck::report() const {
  std::ostringstream s;
  for (const CheckItem& i : items)
    s << (i.passed ? "PASS  " : "FAIL  ") << i.name << (i.detail.empty() ? "" : ": " + i.detail)
      << "\n";
  return s.str();
}

ModelCheck check_model(const Model& model, std::span<const double> p, double speed,
                       double tolerance) {
  ModelCheck out;
  out.items.push_back(parameters_item(model));

  CheckItem assembly{"mechanism assembles at the given parameters", false, ""};
  Eigen::VectorXd q;
  try {
    model.check_parameters(p);
    Mechanism<double> m;
    build_mechanism(model, p, m);
    (void)analyse_topology(m);
    q = check_assembly(model, p);
    assembly.passed = true;
    assembly.detail = counted(model.coordinates(), "coordinate") + ", " +
                      counted(model.dof(), "degree") + " of freedom";
  } catch (const std::exception& e) {
    assembly.detail = e.what();
  }
  out.items.push_back(assembly);
  if (!assembly.passed) return out;

  CheckItem mass{"mass matrix symmetric positive definite (at the starting pose)", false, ""};
  {
    Workspace ws;
    Tangent t;
    const Eigen::VectorXd lambda = Eigen::VectorXd::Zero(model.topology().constraints);
    evaluate_tangent(model, ws, p, 0.0, q, lambda, true, t);
    const Reduction red = reduce(t.A, model.coordinates(), model.preferred_independent());
    const Eigen::MatrixXd M = red.R.transpose() * t.M * red.R;
    const double asym = (M - M.transpose()).norm() / std::max(1e-300, M.norm());
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (M + M.transpose()),
                                                            Eigen::EigenvaluesOnly);
    std::ostringstream d;
    d << "asymmetry " << asym << ", smallest eigenvalue " << es.eigenvalues().minCoeff();
    mass.detail = d.str();
    mass.passed = M.allFinite() && asym <= 1e-10 && es.eigenvalues().minCoeff() > 0.0;
  }
  out.items.push_back(mass);

  CheckItem eq{"equilibrium found at " +
                   [&] {
                     std::ostringstream s;
                     s << speed;
                     return s.str();
                   }() +
                   " rad/s",
               false, ""};
  {
    Workspace ws;
    const Equilibrium e = equilibrium_at(model, ws, p, speed);
    eq.passed = e.status == Status::ok;
    std::ostringstream d;
    d << to_string(e.status) << ", residual " << e.residual << ", " << e.iterations
      << " iterations";
    eq.detail = d.str();
  }
  out.items.push_back(eq);

  CheckItem grad{"sensitivities agree with central differences", false, ""};
  if (eq.passed) {
    const GradientCheck g = check_gradients(model, p, speed, tolerance);
    grad.passed = g.ok;
    std::ostringstream d;
    if (g.status != Status::ok)
      d << "not run: " << to_string(g.status) << (g.worst.empty() ? "" : ", " + g.worst);
    else
      d << "largest relative error " << g.max_error << ", tolerance " << tolerance
        << " beside the differences' estimated error; "
        << (g.ok ? "furthest from its bound " : "failing ") << g.worst;
    grad.detail = d.str();
  } else {
    grad.detail = "not run: no stable equilibrium";
  }
  out.items.push_back(grad);

  out.ok = true;
  for (const CheckItem& i : out.items) out.ok = out.ok && i.passed;
  return out;
}

}  // namespace spinvar
