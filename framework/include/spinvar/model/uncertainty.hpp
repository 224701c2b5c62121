#pragma once
// Toleranced design variables: a tolerance T, a distribution, correlations between them.
#include <Eigen/Dense>
#include <cstddef>
#include <string>
#include <vector>

namespace spinvar {

enum class Distribution { normal, uniform };

struct Tolerance {
  std::size_t parameter = 0;  // index into the model's ParameterSet
  double half_width = 0.0;    // absolute T; a normal has T = 3 sigma, a uniform is +-T
  Distribution distribution = Distribution::normal;
  // Given as a fraction of the nominal (T = relative x |value|, and it follows a moving nominal
  // in an optimisation); 0 when given as an absolute half-width.
  double relative = 0.0;
};

struct Correlation {
  std::size_t a = 0, b = 0;  // positions in ToleranceCase::tolerances
  double rho = 0.0;
};

struct ToleranceCase {
  std::string name;
  std::vector<Tolerance> tolerances;
  std::vector<Correlation> correlations;
};

double standard_deviation(const Tolerance& t);

// Covariance of the toleranced variables, in the order of c.tolerances.
Eigen::MatrixXd covariance(const ToleranceCase& c);

// The correlation matrix of the toleranced variables.
Eigen::MatrixXd correlation(const ToleranceCase& c);

// A factor L with L L^T = correlation(c) that also exists for singular (rho = 1) cases.
Eigen::MatrixXd correlation_factor(const ToleranceCase& c);

// Standard deviation of a linear function with gradient g over the toleranced variables.
double propagate(const Eigen::VectorXd& gradient, const Eigen::MatrixXd& covariance);

}  // namespace spinvar
