#include "analysis/stability.hpp"

#include <cmath>
#include <limits>

namespace spinvar::detail {
namespace {

// `spectrum`'s own object if nothing else shares it (the equilibrium Continuation recycles), so
// that its buffers are reused; else a new one. It was made non-const (make_shared<Spectrum>).
Spectrum& writable(std::shared_ptr<const Spectrum>& spectrum) {
  if (spectrum && spectrum.use_count() == 1) return const_cast<Spectrum&>(*spectrum);
  auto fresh = std::make_shared<Spectrum>();
  Spectrum& s = *fresh;
  spectrum = std::move(fresh);
  return s;
}

}  // namespace

// Sets `spectrum` to what the modal analysis can reuse, or null, and w.directions.
StabilityCheck check_stability(const Tangent& full, const Reduction& red, double tol,
                               StabilityScratch& w, std::shared_ptr<const Spectrum>& spectrum) {
  StabilityCheck s;
  w.directions.count = 0;
  if (!red.valid) {
    spectrum.reset();
    return s;
  }
  const Eigen::MatrixXd& R = red.R;
  // The matrices linearise() will give the modal analysis, so that it can reuse the
  // decompositions made here.
  Linearisation& lin = w.lin;
  reduce_tangent(full, R, lin, w.work);
  if (lin.status != Status::ok) {
    spectrum.reset();
    return s;
  }
  const Eigen::MatrixXd &K = lin.K, &M = lin.M, &C = lin.C;
  w.Ks = 0.5 * (K + K.transpose());
  detail::GeneralizedSymmetricEigen& es = w.symmetric;
  es.compute(w.Ks, M);
  if (es.info() != Eigen::Success) {
    spectrum.reset();
    return s;
  }
  const Eigen::VectorXd& mu = es.eigenvalues();
  const double scale = mu.cwiseAbs().maxCoeff() + std::numeric_limits<double>::min();
  s.min_stiffness = mu.minCoeff();
  for (Eigen::Index i = 0; i < mu.size(); ++i) {
    if (mu(i) >= -tol * scale) continue;
    Eigen::VectorXd& v = w.directions.add();
    v.noalias() = R * es.eigenvectors().col(i);
    v /= v.lpNorm<Eigen::Infinity>();
    for (Eigen::Index k = 0; k < v.size(); ++k)
      if (std::abs(v(k)) > 1e-6) {
        if (v(k) < 0) v = -v;
        break;
      }
  }
  // Each field is set or emptied, as in a new one.
  Spectrum& sp = writable(spectrum);
  sp.K = K;
  sp.C = C;
  sp.M = M;
  sp.symmetric = false;
  const bool conservative = C.squaredNorm() <= 1e-24 * K.norm() * M.norm() &&
                            (K - K.transpose()).norm() <= 1e-10 * (K.norm() + 1e-300);
  if (conservative) {
    s.stable = w.directions.count == 0;
    sp.first_order.resize(0);
    // The modal analysis's symmetric-definite path solves (lin.K, lin.M): the same as (Ks, M)
    // only where linearise symmetrised K (0.5 (K + K^T) of a symmetric K is K exactly).
    if (!lin.damped && lin.symmetric) {
      sp.symmetric = true;
      sp.values = mu;
      sp.vectors = es.eigenvectors();
    } else {
      sp.values.resize(0);
      sp.vectors.resize(0, 0);
    }
    return s;
  }
  sp.values.resize(0);
  sp.vectors.resize(0, 0);
  // Damping or gyroscopic terms: judge by the eigenvalues of the first-order form.
  first_order_matrix(lin, w.A, w.lu, w.X);
  w.general.compute(w.A, false);
  if (w.general.info() != Eigen::Success) {
    spectrum.reset();
    return s;
  }
  sp.first_order = w.general.eigenvalues();
  const double lscale = 1.0 + sp.first_order.cwiseAbs().maxCoeff();
  s.stable = sp.first_order.real().maxCoeff() <= tol * 1e2 * lscale;
  return s;
}

}  // namespace spinvar::detail
