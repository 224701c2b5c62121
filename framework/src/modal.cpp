#include "spinvar/modal.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace spinvar {
namespace {

using cd = std::complex<double>;

// Right and left null vectors of P(lambda) from its smallest singular triple.
void null_vectors(const Linearisation& lin, cd lambda, Mode& m) {
  const Eigen::MatrixXcd P =
      (lambda * lambda) * lin.M.cast<cd>() + lambda * lin.C.cast<cd>() + lin.K.cast<cd>();
  Eigen::JacobiSVD<Eigen::MatrixXcd> svd(P, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const auto last = P.cols() - 1;
  m.right = svd.matrixV().col(last);
  m.left = svd.matrixU().col(last).conjugate();
}

// The reported quantities of the pair (eigenvalue, partner), from its product and sum (modal.hpp).
// With `shape` false, only the frequencies.
void fill(const Linearisation& lin, Mode& m, bool vectors = true, bool shape = true) {
  const cd l = m.eigenvalue, p = m.partner;
  const double product = (l * p).real(), sum = (l + p).real();
  m.natural_frequency = std::sqrt(std::abs(product));
  m.frequency = l.imag() > 0 ? l.imag() : 0.0;
  // + 0.0 turns -0 into 0 for undamped modes.
  m.damping_ratio = m.natural_frequency > 0 ? -sum / (2.0 * m.natural_frequency) + 0.0 : 0.0;
  if (!vectors) {
    if (shape) {
      m.shape = lin.R.rows() > 0 && lin.R.cols() == m.right.size()
                    ? Eigen::VectorXcd(lin.R.cast<cd>() * m.right)
                    : m.right;
      const double norm = m.shape.norm();
      if (norm > 0) m.shape /= norm;
    }
    return;
  }
  const cd d = m.left.transpose() * ((2.0 * l) * lin.M.cast<cd>() + lin.C.cast<cd>()) * m.right;
  m.condition = std::abs(d) > 0 ? m.left.norm() * m.right.norm() / std::abs(d)
                                : std::numeric_limits<double>::infinity();
  m.shape = lin.R.rows() > 0 && lin.R.cols() == m.right.size()
                ? Eigen::VectorXcd(lin.R.cast<cd>() * m.right)
                : m.right;
  const double norm = m.shape.norm();
  if (norm > 0) m.shape /= norm;
}

}  // namespace

bool root_is_real(cd lambda, double scale) {
  const double eps = std::numeric_limits<double>::epsilon();
  return std::abs(lambda.imag()) <= 8.0 * std::sqrt(eps) * std::sqrt(std::abs(lambda) * scale);
}

double mac(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b) {
  const double na = a.squaredNorm(), nb = b.squaredNorm();
  if (na == 0 || nb == 0) return 0.0;
  return std::norm(a.dot(b)) / (na * nb);
}

ModalResult modal_analysis(const Linearisation& lin, ModalDetail detail) {
  const bool full = detail == ModalDetail::full;
  ModalResult r;
  if (without_equilibrium(lin.status) || lin.status == Status::failed) {
    r.status = lin.status;
    return r;
  }
  const auto n = lin.K.rows();
  // The stability check's decomposition of these very matrices, where it made one.
  const Spectrum* known = spectrum_of(lin);
  if (!lin.damped && lin.symmetric) {
    r.symmetric_path = true;
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es;
    if (!known || !known->symmetric) {
      es.compute(lin.K, lin.M);
      if (es.info() != Eigen::Success) {
        r.status = Status::failed;
        return r;
      }
    }
    const Eigen::VectorXd& values = known && known->symmetric ? known->values : es.eigenvalues();
    const Eigen::MatrixXd& vectors = known && known->symmetric ? known->vectors : es.eigenvectors();
    const double scale = values.cwiseAbs().maxCoeff() + 1e-300;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double mu = values(i);
      Mode m;
      if (full || n > 1) m.right = vectors.col(i).cast<cd>();  // M-normalised
      if (full) m.left = m.right;
      if (mu > 0) {
        m.eigenvalue = cd(0.0, std::sqrt(mu));
      } else {
        m.eigenvalue = cd(std::sqrt(-mu), 0.0);
        m.status = Status::unstable;
      }
      if (std::abs(mu) <= 1e-12 * scale) m.status = Status::near_bifurcation;
      m.partner = std::conj(m.eigenvalue);
      if (m.status == Status::unstable) m.partner = -m.eigenvalue;
      fill(lin, m, full, n > 1);
      r.modes.push_back(std::move(m));
    }
    return r;
  }

  // General C: the first-order form x' = A x with x = (q, qd).
  Eigen::VectorXcd ev;
  if (known && known->first_order.size() == 2 * n) {
    ev = known->first_order;
  } else {
    Eigen::EigenSolver<Eigen::MatrixXd> es(first_order_matrix(lin), false);
    if (es.info() != Eigen::Success) {
      r.status = Status::failed;
      return r;
    }
    ev = es.eigenvalues();
  }
  const double scale = ev.cwiseAbs().maxCoeff() + 1e-300;
  std::vector<cd> complex_roots, real_roots;
  for (Eigen::Index i = 0; i < ev.size(); ++i) {
    if (!root_is_real(ev(i), scale)) {
      if (ev(i).imag() > 0) complex_roots.push_back(ev(i));
    } else {
      real_roots.emplace_back(ev(i).real(), 0.0);
    }
  }
  for (cd l : complex_roots) {
    Mode m;
    m.eigenvalue = l;
    m.partner = std::conj(l);
    if (l.real() > 1e-12 * scale) m.status = Status::unstable;
    // A single mode has nothing to be told apart from: no null vectors for the frequencies.
    if (full || n > 1) null_vectors(lin, l, m);
    fill(lin, m, full, n > 1);
    r.modes.push_back(std::move(m));
  }
  // Real roots pair up as overdamped modes, slow root first (nearest zero).
  std::sort(real_roots.begin(), real_roots.end(), [](cd a, cd b) { return a.real() > b.real(); });
  for (std::size_t i = 0; i < real_roots.size(); i += 2) {
    Mode m;
    m.eigenvalue = real_roots[i];
    m.partner = i + 1 < real_roots.size() ? real_roots[i + 1] : real_roots[i];
    m.status = m.eigenvalue.real() > 1e-12 * scale ? Status::unstable : Status::overdamped;
    if (full) {
      Mode fast;
      null_vectors(lin, m.partner, fast);
      m.partner_right = std::move(fast.right);
      m.partner_left = std::move(fast.left);
    }
    if (full || n > 1) null_vectors(lin, m.eigenvalue, m);
    fill(lin, m, full, n > 1);
    r.modes.push_back(std::move(m));
  }
  std::sort(r.modes.begin(), r.modes.end(),
            [](const Mode& a, const Mode& b) { return a.natural_frequency < b.natural_frequency; });
  return r;
}

void track_modes(const ModalResult& previous, ModalResult& current) {
  const std::size_t n = current.modes.size();
  if (n < 2 || previous.modes.size() != n) return;
  Eigen::MatrixXd m(n, n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      const Mode& a = previous.modes[i];
      const Mode& b = current.modes[j];
      const bool shapes = a.shape.size() > 0 && a.shape.size() == b.shape.size();
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
          shapes ? mac(a.shape, b.shape) : mac(a.right, b.right);
    }
  std::vector<int> assign(n);
  std::iota(assign.begin(), assign.end(), 0);
  if (n <= 6) {
    // Every permutation (at most 720): the largest total MAC, the first such in
    // lexicographic order (the identity wins a tie).
    std::vector<int> perm = assign;
    double best = -1.0;
    do {
      double total = 0.0;
      for (std::size_t i = 0; i < n; ++i) total += m(static_cast<Eigen::Index>(i), perm[i]);
      if (total > best + 1e-12) {
        best = total;
        assign = perm;
      }
    } while (std::next_permutation(perm.begin(), perm.end()));
  } else {
    for (std::size_t k = 0; k < n; ++k) {
      Eigen::Index i = 0, j = 0;
      m.maxCoeff(&i, &j);
      assign[static_cast<std::size_t>(i)] = static_cast<int>(j);
      m.row(i).setConstant(-1.0);
      m.col(j).setConstant(-1.0);
    }
  }
  std::vector<Mode> ordered;
  ordered.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    ordered.push_back(std::move(current.modes[static_cast<std::size_t>(assign[i])]));
  current.modes = std::move(ordered);
}

}  // namespace spinvar
