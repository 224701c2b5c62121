#pragma once
// Eigenvalue sensitivities (eq. 27, with left eigenvectors for a general C). The matrix
// derivatives are total: they include the move of the equilibrium with the design variable,
// dq*/db = K^-1 dF/db (implicit function theorem).
#include <Eigen/Dense>
#include <span>
#include <vector>

#include "spinvar/equilibrium.hpp"
#include "spinvar/modal.hpp"

namespace spinvar {

struct Sensitivity {
  Status status = Status::ok;
  std::vector<std::size_t> variables;  // parameter indices, the columns below
  Eigen::MatrixXd dq;                  // d q* / d b: coordinates x variables
  Eigen::MatrixXcd dlambda;            // modes x variables
  Eigen::MatrixXd dfrequency;          // d Im(lambda) / d b
  Eigen::MatrixXd dnatural;            // d |lambda| / d b
  Eigen::MatrixXd ddamping;            // d zeta / d b
};

// Sensitivities of every mode in `modal` (in its order) to the parameters `vars`.
Sensitivity sensitivities(const Model& model, Workspace& ws, std::span<const double> params,
                          double speed, const Equilibrium& eq, const Linearisation& lin,
                          const ModalResult& modal, std::span<const std::size_t> vars);

}  // namespace spinvar
