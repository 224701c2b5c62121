#pragma once
// Quadrature over the toleranced variables: Gauss rules for a probability density (standard
// normal: Gauss-Hermite; uniform on [-1, 1]: Gauss-Legendre), computed by Golub-Welsch from the
// Jacobi matrix with Eigen's symmetric tridiagonal eigen-solver, their tensor products and
// Smolyak sparse grids, and an adaptive Gauss-Kronrod rule for integrands with kinks (the
// accuracy study's reference). Weights are probabilities: a rule's weights sum to 1.
#include <Eigen/Dense>
#include <cstddef>
#include <functional>
#include <span>
#include <string_view>
#include <vector>

#include "spinvar/model/uncertainty.hpp"

namespace spinvar {

// The density a one-dimensional rule integrates against.
enum class RuleKind {
  hermite,   // standard normal density, nodes on the real line
  legendre,  // uniform density 1/2 on [-1, 1]
};

struct Rule1D {
  std::vector<double> nodes, weights;  // n each, nodes ascending, symmetric about 0
};

// The n-point Gauss rule for `kind` (exact for polynomials of degree up to 2n - 1), n from 1 to
// max_rule_points. The nodes are made exactly symmetric (the middle one of an odd rule is 0).
// Throws std::invalid_argument outside that range.
Rule1D gauss_rule(RuleKind kind, int n);
inline constexpr int max_rule_points = 200;

// A grid in d dimensions: row-major nodes (size() x dim), one weight per node. Sparse grids
// have negative weights; every grid's weights sum to 1.
struct Grid {
  std::size_t dim = 0;
  std::vector<double> nodes, weights;
  std::size_t size() const { return weights.size(); }
  std::span<const double> node(std::size_t i) const { return {nodes.data() + i * dim, dim}; }
};

// The tensor product of the `level`-point Gauss rules, one per dimension (kinds[j] for
// dimension j): level^d nodes, exact for polynomials of degree up to 2 level - 1 in each variable.
Grid tensor_grid(std::span<const RuleKind> kinds, int level);

// The Smolyak sparse grid of `level` over the non-nested Gauss rules with i points at level i
// (Smolyak's combination formula, sum over 1-based multi-indices i with
// level <= |i| <= level + d - 1 of (-1)^(level + d - 1 - |i|) C(d - 1, level + d - 1 - |i|)
// times the tensor rule of i); nodes that coincide (the centre, shared by every odd rule) are
// merged. Exact for polynomials of total degree up to 2 level - 1; in one dimension it is the
// tensor rule. `level` from 1.
Grid smolyak_grid(std::span<const RuleKind> kinds, int level);

// Nodes of those grids without building them (to refuse a grid that is too large).
double tensor_grid_size(std::size_t dim, int level);
double smolyak_grid_size(std::size_t dim, int level);  // before merging: an upper bound

// How a tolerance case's variables are integrated over: independent latent variables (standard
// normals, or uniforms on [-1, 1] for a uniform variable correlated with nothing), and the map
// from a point of them onto the parameters, with the same marginals and Gaussian copula as
// Monte Carlo's draw_sample. A singular correlation (rho = 1) has fewer latent variables than
// tolerances.
class LatentSpace {
 public:
  explicit LatentSpace(const ToleranceCase& c);
  std::size_t dim() const { return kinds_.size(); }
  const std::vector<RuleKind>& kinds() const { return kinds_; }
  // The parameters (a copy of `nominal` with the toleranced variables moved) at latent point x.
  void map(std::span<const double> nominal, std::span<const double> x,
           std::vector<double>& values) const;

 private:
  const ToleranceCase* case_;
  Eigen::MatrixXd factor_;  // tolerances x latent: correlated normals z = factor_ * x
  std::vector<RuleKind> kinds_;
  std::vector<int> uniform_of_;  // latent j: the tolerance it is uniform for, or -1
};

// Adaptive Gauss-Kronrod (7-point Gauss inside the 15-point Kronrod rule, abscissae from
// Boost.Math) of a vector-valued integrand over [a, b]: intervals are bisected where the
// Kronrod-Gauss difference is largest until the summed estimate is below
// max(abs_tol, rel_tol * |integral|) in every component, or `max_intervals` is reached.
struct AdaptiveResult {
  std::vector<double> value, error;  // per component; error: the summed |K15 - G7| estimates
  std::size_t evaluations = 0, intervals = 0;
  bool converged = false;
};
AdaptiveResult adaptive_gauss_kronrod(const std::function<void(double x, std::span<double> out)>& f,
                                      std::size_t components, double a, double b, double abs_tol,
                                      double rel_tol, std::size_t max_intervals = 2000);

}  // namespace spinvar
