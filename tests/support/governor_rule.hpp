#pragma once
// The rule for trusting first order (spinvar/analysis/moments.hpp) restated on the governor's
// closed form, for the tests: first order is doubtful where zero damped frequency, zero natural
// frequency or critical damping is within 3 of its standard deviations; the excess is the
// largest of 3 std / distance, above 1 doubtful.
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "plugins/governor/closed_form.hpp"

namespace spinvar::test {

struct GovernorSpread {
  double frequency = 0, natural = 0, damping = 0;              // the closed form's values
  double frequency_std = 0, natural_std = 0, damping_std = 0;  // first order
  double excess = 0;
};

// First-order stds at one closed-form point over independent variables (ParamIndex, sigma).
// The natural frequency is sqrt(K / M), so d omega_n = omega_n (dK / K - dM / M) / 2.
inline GovernorSpread governor_spread(const governor::Point& pt,
                                      const std::vector<std::pair<int, double>>& sigmas) {
  GovernorSpread s;
  s.frequency = pt.frequency;
  s.natural = std::sqrt(pt.K / pt.M);
  s.damping = pt.damping_ratio;
  double vf = 0, vn = 0, vz = 0;
  for (const auto& [b, sigma] : sigmas) {
    const double dn = 0.5 * s.natural * (pt.dK[b] / pt.K - pt.dM[b] / pt.M);
    vf += std::pow(pt.dfrequency[b] * sigma, 2);
    vn += std::pow(dn * sigma, 2);
    vz += std::pow(pt.ddamping[b] * sigma, 2);
  }
  s.frequency_std = std::sqrt(vf);
  s.natural_std = std::sqrt(vn);
  s.damping_std = std::sqrt(vz);
  s.excess = std::max({3 * s.frequency_std / s.frequency, 3 * s.natural_std / s.natural,
                       3 * s.damping_std / std::abs(1 - s.damping)});
  return s;
}

}  // namespace spinvar::test
