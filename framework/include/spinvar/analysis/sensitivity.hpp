#pragma once
// Eigenvalue sensitivities (eq. 27, with left eigenvectors for a general C). The matrix
// derivatives are total: they include the move of the equilibrium with the design variable,
// dq*/db = K^-1 dF/db (implicit function theorem).
#include <Eigen/Dense>
#include <span>
#include <vector>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/modal.hpp"

namespace spinvar {

struct Sensitivity {
  Status status = Status::ok;
  std::vector<std::size_t> variables;  // parameter indices, the columns below
  Eigen::MatrixXd dq;                  // d q* / d b: coordinates x variables
  Eigen::MatrixXcd dlambda;            // modes x variables
  Eigen::MatrixXcd dpartner;           // of each mode's partner root (conj(dlambda) if complex)
  // Of the reported quantities (modal.hpp), by reported_derivatives:
  Eigen::MatrixXd dfrequency;  // d frequency / d b: d Im(lambda), 0 for two real roots
  Eigen::MatrixXd dnatural;    // d natural_frequency / d b, d sqrt(|lambda partner|)
  Eigen::MatrixXd ddamping;    // d damping_ratio / d b, d (-(lambda + partner) / (2 natural))
};

// The derivatives of a mode's reported frequency, natural frequency and damping ratio
// (modal.hpp: from the product and the sum of its roots) given the derivatives of its two
// roots along one direction: dpartner = conj(dlambda) for a conjugate pair, the faster root's
// own derivative for two real roots. Exactly what is reported is differentiated: for two real
// roots the damped frequency is 0 in a neighbourhood, so its derivative is 0, and the natural
// frequency and damping ratio move with both roots.
struct ReportedDerivative {
  double dfrequency = 0.0, dnatural = 0.0, ddamping = 0.0;
};
ReportedDerivative reported_derivatives(const Mode& mode, std::complex<double> dlambda,
                                        std::complex<double> dpartner);

// Sensitivities of every mode in `modal` (in its order) to the parameters `vars`.
Sensitivity sensitivities(const Model& model, Workspace& ws, std::span<const double> params,
                          double speed, const Equilibrium& eq, const Linearisation& lin,
                          const ModalResult& modal, std::span<const std::size_t> vars);
// The same into `out`: no allocation once `ws` and `out` have held a point of these sizes.
void sensitivities(const Model& model, Workspace& ws, std::span<const double> params, double speed,
                   const Equilibrium& eq, const Linearisation& lin, const ModalResult& modal,
                   std::span<const std::size_t> vars, Sensitivity& out);

}  // namespace spinvar
