#pragma once
// Modal analysis of the linearised motion (eq. 25): eigenvalues, right and left modes,
// frequencies, damping ratios; modes tracked along a sweep by the modal assurance criterion.
#include <Eigen/Dense>
#include <complex>
#include <vector>

#include "spinvar/linearisation.hpp"
#include "spinvar/status.hpp"

namespace spinvar {

struct Mode {
  Status status = Status::ok;       // ok, overdamped, unstable, near_bifurcation
  std::complex<double> eigenvalue;  // Im >= 0 of a conjugate pair; overdamped: the slower root
  std::complex<double> partner;     // the conjugate, or the faster real root when overdamped
  double frequency = 0.0;           // damped natural frequency Im(lambda), rad/s
  double natural_frequency = 0.0;   // |lambda|, rad/s
  double damping_ratio = 0.0;       // -Re(lambda) / |lambda|
  Eigen::VectorXcd right;           // (lambda^2 M + lambda C + K) right = 0
  Eigen::VectorXcd left;            // left^T (lambda^2 M + lambda C + K) = 0
  double condition = 1.0;           // |left||right| / |left^T (2 lambda M + C) right|
};

struct ModalResult {
  Status status = Status::ok;
  bool symmetric_path = false;  // C = 0, M and K symmetric: real modes
  std::vector<Mode> modes;      // ascending natural frequency unless tracked
};

ModalResult modal_analysis(const Linearisation& lin);

// Modal assurance criterion |a^H b|^2 / (|a|^2 |b|^2).
double mac(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b);

// Reorders current.modes so that mode k is the one most like previous.modes[k] (greedy on
// the MAC matrix), so that mode numbers follow the curves through crossings and veerings.
void track_modes(const ModalResult& previous, ModalResult& current);

}  // namespace spinvar
