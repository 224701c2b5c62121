#include "spinvar/analysis/modal.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "kernel/dense_inplace.hpp"
#include "spinvar/common/contract.hpp"

namespace spinvar {
namespace {

using cd = std::complex<double>;

// The eigensolvers and buffers of one thread's modal analyses and tracking.
struct ModalScratch {
  Eigen::MatrixXcd P;
  Eigen::JacobiSVD<Eigen::MatrixXcd> svd;
  detail::GeneralizedSymmetricEigen symmetric;
  Eigen::EigenSolver<Eigen::MatrixXd> general;
  Eigen::MatrixXd A, X;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;
  Eigen::VectorXcd ev;
  std::vector<cd> complex_roots, real_roots;
  Eigen::MatrixXd mac, kept;
  std::vector<int> assign, perm;
  std::vector<Mode> ordered;
  Eigen::RowVectorXcd row;
};

// Right and left null vectors of P(lambda) from its smallest singular triple.
void null_vectors(const Linearisation& lin, cd lambda, Eigen::VectorXcd& right,
                  Eigen::VectorXcd& left, ModalScratch& s) {
  s.P = (lambda * lambda) * lin.M.cast<cd>() + lambda * lin.C.cast<cd>() + lin.K.cast<cd>();
  s.svd.compute(s.P, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const auto last = s.P.cols() - 1;
  right = s.svd.matrixV().col(last);
  left = s.svd.matrixU().col(last).conjugate();
}

// The right mode in all coordinates, unit norm.
void make_shape(const Linearisation& lin, Mode& m) {
  if (lin.R.rows() > 0 && lin.R.cols() == m.right.size())
    m.shape.noalias() = lin.R.cast<cd>() * m.right;
  else
    m.shape = m.right;
  const double norm = m.shape.norm();
  if (norm > 0) m.shape /= norm;
}

// The reported quantities of the pair (eigenvalue, partner), from its product and sum (modal.hpp).
// With `vectors` false, no condition; the shape only with `shape`. `row` is scratch.
void fill(const Linearisation& lin, Mode& m, bool vectors, bool shape, Eigen::RowVectorXcd& row) {
  const cd l = m.eigenvalue, p = m.partner;
  const double product = (l * p).real(), sum = (l + p).real();
  m.natural_frequency = std::sqrt(std::abs(product));
  m.frequency = l.imag() > 0 ? l.imag() : 0.0;
  // + 0.0 turns -0 into 0 for undamped modes.
  m.damping_ratio = m.natural_frequency > 0 ? -sum / (2.0 * m.natural_frequency) + 0.0 : 0.0;
  if (!vectors) {
    if (shape)
      make_shape(lin, m);
    else
      m.shape.resize(0);
    return;
  }
  // left^T (2 lambda M + C) right, its row-vector product kept in `row`.
  row.noalias() = m.left.transpose() * ((2.0 * l) * lin.M.cast<cd>() + lin.C.cast<cd>());
  const cd d = row * m.right;
  m.condition = std::abs(d) > 0 ? m.left.norm() * m.right.norm() / std::abs(d)
                                : std::numeric_limits<double>::infinity();
  make_shape(lin, m);
}

// The next mode of r, as a new Mode but for its vectors' buffers (each vector is then set or
// emptied by the caller).
Mode& next_mode(ModalResult& r, std::size_t& used) {
  if (used == r.modes.size()) r.modes.emplace_back();
  Mode& m = r.modes[used++];
  m.status = Status::ok;
  m.eigenvalue = m.partner = cd(0.0, 0.0);
  m.frequency = m.natural_frequency = m.damping_ratio = 0.0;
  m.condition = 1.0;
  return m;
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

void modal_analysis(const Linearisation& lin, ModalDetail detail, StepScratch& scratch,
                    ModalResult& r) {
  const bool full = detail == ModalDetail::full;
  r.status = Status::ok;
  r.symmetric_path = false;
  std::size_t used = 0;
  if (without_equilibrium(lin.status) || lin.status == Status::failed) {
    r.status = lin.status;
    r.modes.clear();
    return;
  }
  SPINVAR_DEMAND(lin.K.rows() == lin.K.cols() && lin.M.rows() == lin.K.rows() &&
                 lin.M.cols() == lin.K.cols() && lin.C.rows() == lin.K.rows() &&
                 lin.C.cols() == lin.K.cols());
  ModalScratch& s = scratch.get<ModalScratch>();
  const auto n = lin.K.rows();
  // The stability check's decomposition of these very matrices, where it made one.
  const Spectrum* known = spectrum_of(lin);
  if (!lin.damped && lin.symmetric) {
    r.symmetric_path = true;
    detail::GeneralizedSymmetricEigen& es = s.symmetric;
    if (!known || !known->symmetric) {
      es.compute(lin.K, lin.M);
      if (es.info() != Eigen::Success) {
        r.status = Status::failed;
        r.modes.clear();
        return;
      }
    }
    const Eigen::VectorXd& values = known && known->symmetric ? known->values : es.eigenvalues();
    const Eigen::MatrixXd& vectors = known && known->symmetric ? known->vectors : es.eigenvectors();
    const double scale = values.cwiseAbs().maxCoeff() + 1e-300;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double mu = values(i);
      Mode& m = next_mode(r, used);
      if (full || n > 1)
        m.right = vectors.col(i).cast<cd>();  // M-normalised
      else
        m.right.resize(0);
      if (full)
        m.left = m.right;
      else
        m.left.resize(0);
      m.partner_right.resize(0);
      m.partner_left.resize(0);
      if (mu > 0) {
        m.eigenvalue = cd(0.0, std::sqrt(mu));
      } else {
        m.eigenvalue = cd(std::sqrt(-mu), 0.0);
        m.status = Status::unstable;
      }
      if (std::abs(mu) <= 1e-12 * scale) m.status = Status::near_bifurcation;
      m.partner = std::conj(m.eigenvalue);
      if (m.status == Status::unstable) m.partner = -m.eigenvalue;
      fill(lin, m, full, n > 1, s.row);
    }
    r.modes.resize(used);
    return;
  }

  // General C: the first-order form x' = A x with x = (q, qd).
  Eigen::VectorXcd& ev = s.ev;
  if (known && known->first_order.size() == 2 * n) {
    ev = known->first_order;
  } else {
    first_order_matrix(lin, s.A, s.lu, s.X);
    s.general.compute(s.A, false);
    if (s.general.info() != Eigen::Success) {
      r.status = Status::failed;
      r.modes.clear();
      return;
    }
    ev = s.general.eigenvalues();
  }
  const double scale = ev.cwiseAbs().maxCoeff() + 1e-300;
  std::vector<cd>&complex_roots = s.complex_roots, &real_roots = s.real_roots;
  complex_roots.clear();
  real_roots.clear();
  for (Eigen::Index i = 0; i < ev.size(); ++i) {
    if (!root_is_real(ev(i), scale)) {
      if (ev(i).imag() > 0) complex_roots.push_back(ev(i));
    } else {
      real_roots.emplace_back(ev(i).real(), 0.0);
    }
  }
  for (cd l : complex_roots) {
    Mode& m = next_mode(r, used);
    m.eigenvalue = l;
    m.partner = std::conj(l);
    if (l.real() > 1e-12 * scale) m.status = Status::unstable;
    m.partner_right.resize(0);
    m.partner_left.resize(0);
    // A single mode has nothing to be told apart from: no null vectors for the frequencies.
    if (full || n > 1) {
      null_vectors(lin, l, m.right, m.left, s);
    } else {
      m.right.resize(0);
      m.left.resize(0);
    }
    fill(lin, m, full, n > 1, s.row);
  }
  // Real roots pair up as overdamped modes, slow root first (nearest zero).
  std::sort(real_roots.begin(), real_roots.end(), [](cd a, cd b) { return a.real() > b.real(); });
  for (std::size_t i = 0; i < real_roots.size(); i += 2) {
    Mode& m = next_mode(r, used);
    m.eigenvalue = real_roots[i];
    m.partner = i + 1 < real_roots.size() ? real_roots[i + 1] : real_roots[i];
    m.status = m.eigenvalue.real() > 1e-12 * scale ? Status::unstable : Status::overdamped;
    if (full) {
      null_vectors(lin, m.partner, m.partner_right, m.partner_left, s);
    } else {
      m.partner_right.resize(0);
      m.partner_left.resize(0);
    }
    if (full || n > 1) {
      null_vectors(lin, m.eigenvalue, m.right, m.left, s);
    } else {
      m.right.resize(0);
      m.left.resize(0);
    }
    fill(lin, m, full, n > 1, s.row);
  }
  r.modes.resize(used);
  std::sort(r.modes.begin(), r.modes.end(),
            [](const Mode& a, const Mode& b) { return a.natural_frequency < b.natural_frequency; });
}

ModalResult modal_analysis(const Linearisation& lin, ModalDetail detail) {
  ModalResult r;
  StepScratch scratch;
  modal_analysis(lin, detail, scratch, r);
  return r;
}

double track_modes(const ModalResult& previous, ModalResult& current, StepScratch& scratch) {
  const std::size_t n = current.modes.size();
  if (n < 2 || previous.modes.size() != n) return 1.0;
  ModalScratch& s = scratch.get<ModalScratch>();
  Eigen::MatrixXd& m = s.mac;
  m.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      const Mode& a = previous.modes[i];
      const Mode& b = current.modes[j];
      const bool shapes = a.shape.size() > 0 && a.shape.size() == b.shape.size();
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
          shapes ? mac(a.shape, b.shape) : mac(a.right, b.right);
    }
  s.kept = m;  // the greedy assignment below overwrites m
  std::vector<int>& assign = s.assign;
  assign.resize(n);
  std::iota(assign.begin(), assign.end(), 0);
  if (n <= 6) {
    // Every permutation (at most 720): the largest total MAC, the first such in
    // lexicographic order (the identity wins a tie).
    std::vector<int>& perm = s.perm;
    perm = assign;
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
  // The margin of pair (r, c): by how much its MAC beats the best rival of either mode, over
  // what it would be for a step of zero speed, where the current modes are the previous ones and
  // a rival's MAC is that between two previous modes (shapes need not be orthogonal). Modes with
  // the same eigenvalue have no order to keep, so they are not each other's rivals.
  auto shape = [](const Mode& x) -> const Eigen::VectorXcd& {
    return x.shape.size() > 0 ? x.shape : x.right;
  };
  auto degenerate = [&](Eigen::Index a, Eigen::Index b) {
    const std::complex<double> la = previous.modes[static_cast<std::size_t>(a)].eigenvalue;
    const std::complex<double> lb = previous.modes[static_cast<std::size_t>(b)].eigenvalue;
    return std::abs(la - lb) <= 1e-8 * std::max(std::abs(la), std::abs(lb));
  };
  double margin = 1.0;
  const Eigen::MatrixXd& k = s.kept;
  const auto nn = static_cast<Eigen::Index>(n);
  for (Eigen::Index r = 0; r < nn; ++r) {
    const Eigen::Index c = assign[static_cast<std::size_t>(r)];
    double other = 0.0, self = 0.0;
    for (Eigen::Index j = 0; j < nn; ++j) {
      if (j == r || degenerate(r, j)) continue;
      other = std::max(other, k(r, assign[static_cast<std::size_t>(j)]));
      other = std::max(other, k(j, c));
      self = std::max(self, mac(shape(previous.modes[static_cast<std::size_t>(r)]),
                                shape(previous.modes[static_cast<std::size_t>(j)])));
    }
    margin = std::min(margin, (k(r, c) - other) / std::max(1e-12, 1.0 - self));
  }
  // Moved, not copied (a Mode's move swaps its vectors' buffers), through the scratch's modes.
  std::vector<Mode>& ordered = s.ordered;
  ordered.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    ordered[i] = std::move(current.modes[static_cast<std::size_t>(assign[i])]);
  current.modes.swap(ordered);
  return margin;
}

double track_modes(const ModalResult& previous, ModalResult& current) {
  StepScratch scratch;
  return track_modes(previous, current, scratch);
}

}  // namespace spinvar
