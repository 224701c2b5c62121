#pragma once
// Modal analysis of the linearised motion (eq. 25): eigenvalues, right and left modes,
// frequencies, damping ratios; modes tracked along a sweep by the modal assurance criterion.
#include <Eigen/Dense>
#include <complex>
#include <vector>

#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/common/status.hpp"

namespace spinvar {

// A mode is a pair of roots (lambda, partner) of det(lambda^2 M + lambda C + K) = 0: a conjugate
// pair, or two real roots. Its reported quantities come from the pair's product and sum, one
// formula for both kinds, continuous through critical damping:
//   natural_frequency = sqrt(|lambda partner|)            (|lambda| for a conjugate pair)
//   damping_ratio     = -(lambda + partner) / (2 natural)  (-Re lambda / |lambda|; >= 1 if real)
//   frequency         = Im lambda (the damped frequency), 0 for two real roots: it is defined
//                       for every design and continuous (a square-root edge) at critical damping.
// The sensitivities differentiate exactly these (reported_derivatives, sensitivity.hpp).
struct Mode {
  Status status = Status::ok;       // ok, overdamped, unstable, near_bifurcation
  std::complex<double> eigenvalue;  // Im >= 0 of a conjugate pair; overdamped: the slower root
  std::complex<double> partner;     // the conjugate, or the faster real root when overdamped
  double frequency = 0.0;           // damped natural frequency Im(lambda), rad/s; 0 overdamped
  double natural_frequency = 0.0;   // sqrt(|lambda partner|), rad/s
  double damping_ratio = 0.0;       // -(lambda + partner) / (2 natural_frequency)
  Eigen::VectorXcd right;           // (lambda^2 M + lambda C + K) right = 0
  Eigen::VectorXcd left;            // left^T (lambda^2 M + lambda C + K) = 0
  // Two real roots: the null vectors at the partner (the faster root), for its derivative.
  Eigen::VectorXcd partner_right, partner_left;
  // The right mode in all coordinates (R right, Linearisation::R), unit norm: what tracking
  // compares, so that a change of the reduction's split between speeds does not matter.
  Eigen::VectorXcd shape;
  double condition = 1.0;  // |left||right| / |left^T (2 lambda M + C) right|
};

struct ModalResult {
  Status status = Status::ok;
  bool symmetric_path = false;  // C = 0, M and K symmetric: real modes
  std::vector<Mode> modes;      // ascending natural frequency unless tracked
};

// How much of each mode to compute. `frequencies` is what a Monte Carlo sample reports and tracks
// by: the eigenvalues, frequencies, damping ratios and statuses exactly as `full` gives them, and
// the shapes only where there are two modes or more to track; no left vectors, no condition, and
// for a single mode no null-space SVD at all.
enum class ModalDetail { full, frequencies };

ModalResult modal_analysis(const Linearisation& lin, ModalDetail detail = ModalDetail::full);
// The same into `out`, reusing its modes' buffers and the eigensolvers kept in `scratch` (a
// Workspace's `modal`): no allocation once they have their sizes.
void modal_analysis(const Linearisation& lin, ModalDetail detail, StepScratch& scratch,
                    ModalResult& out);

// Modal assurance criterion |a^H b|^2 / (|a|^2 |b|^2).
double mac(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b);

// Whether the root lambda of a real quadratic eigenproblem is taken as real: |Im lambda| within
// the rounding an eigen solver leaves on a (nearly) double real root, which splits it by about
// sqrt(eps) of the spectrum's scale: |Im lambda| <= 8 sqrt(eps) sqrt(|lambda| scale), with
// `scale` the largest root's modulus. Either reading gives nearly the same reported quantities
// (they are continuous at critical damping); the test only decides the status.
bool root_is_real(std::complex<double> lambda, double scale);

// Reorders current.modes so that mode k is the one most like previous.modes[k] (MAC on the
// shapes in all coordinates): the assignment maximising the total MAC, exact for up to 6 modes
// (all 720 permutations), greedy beyond; so that mode numbers follow the curves through crossings
// and veerings. Every caller tracks from the last point that had a modal result (a failed point
// in between is skipped, on the nominal path and in the samples alike). Returns the match's
// margin: over the matched pairs, the least by which a pair's MAC beats the best rival MAC of
// either of its modes, relative to that for a step of zero length (1 - the largest MAC between
// two previous modes), so 1 for an exact match whether or not the shapes are orthogonal, and
// near 0 or below when the match is ambiguous; 1 with fewer than two modes. Previous modes with
// the same eigenvalue are not each other's rivals.
double track_modes(const ModalResult& previous, ModalResult& current);
// The same with its buffers in `scratch` (modal_analysis's).
double track_modes(const ModalResult& previous, ModalResult& current, StepScratch& scratch);

}  // namespace spinvar
