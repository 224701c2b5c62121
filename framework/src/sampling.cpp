#include "spinvar/sampling.hpp"

#include <boost/math/special_functions/erf.hpp>
#include <boost/random/sobol.hpp>
#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <string>

#include "splitmix.hpp"

namespace spinvar {
namespace {

using Sobol32 = boost::random::sobol_engine<std::uint32_t, 32u>;

std::uint32_t reverse_bits(std::uint32_t x) {
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0F0F0F0Fu) | ((x & 0x0F0F0F0Fu) << 4);
  x = ((x >> 8) & 0x00FF00FFu) | ((x & 0x00FF00FFu) << 8);
  return (x >> 16) | (x << 16);
}

// A seeded bijection of 32-bit words in which each output bit depends only on the input bits
// at and below it (xor with a product by an even number, adding, multiplying by an odd number):
// Laine and Karras' permutation with Burley's constants (JCGT 9(4), 2020). Applied to the
// bit-reversed coordinate it permutes each binary digit depending on the digits before it,
// which is Owen's nested uniform scramble.
std::uint32_t nested_permutation(std::uint32_t x, std::uint32_t seed) {
  x ^= x * 0x3d20adeau;
  x += seed;
  x *= (seed >> 16) | 1u;
  x ^= x * 0x05526c56u;
  x ^= x * 0x53a22864u;
  return x;
}

std::uint32_t owen_scramble(std::uint32_t x, std::uint32_t seed) {
  return reverse_bits(nested_permutation(reverse_bits(x), seed));
}

// One independent stream per (seed, coordinate).
std::uint64_t stream_seed(std::uint64_t seed, std::size_t j) {
  detail::SplitMix mix{seed};
  return mix.next() ^
         (static_cast<std::uint64_t>(j) * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull);
}

constexpr double kTwoTo32 = 4294967296.0;

}  // namespace

double normal_quantile(double u) { return -std::numbers::sqrt2 * boost::math::erfc_inv(2.0 * u); }

std::size_t sobol_max_dimension() { return boost::random::default_sobol_table::max_dimension; }

std::vector<double> sobol_points(std::size_t n, std::size_t d, std::uint64_t seed) {
  if (d == 0 || d > sobol_max_dimension())
    throw std::invalid_argument("sobol_points: dimension " + std::to_string(d) + " outside 1.." +
                                std::to_string(sobol_max_dimension()));
  std::vector<std::uint32_t> scramble(d);
  for (std::size_t j = 0; j < d; ++j) {
    detail::SplitMix rng{stream_seed(seed, j)};
    scramble[j] = static_cast<std::uint32_t>(rng.next() >> 32);
  }
  std::vector<double> u(n * d);
  // Boost's engine leaves out the origin, point 0 of the sequence; it is put back in front.
  Sobol32 engine(d);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < d; ++j) {
      const std::uint32_t x = i == 0 ? 0u : static_cast<std::uint32_t>(engine());
      u[i * d + j] = (static_cast<double>(owen_scramble(x, scramble[j])) + 0.5) / kTwoTo32;
    }
  return u;
}

std::vector<double> latin_hypercube_points(std::size_t n, std::size_t d, std::uint64_t seed) {
  std::vector<double> u(n * d);
  std::vector<std::size_t> stratum(n);
  for (std::size_t j = 0; j < d; ++j) {
    detail::SplitMix rng{stream_seed(seed, j)};
    std::iota(stratum.begin(), stratum.end(), std::size_t{0});
    for (std::size_t k = n; k > 1; --k)  // Fisher-Yates
      std::swap(stratum[k - 1], stratum[static_cast<std::size_t>(rng.next() % k)]);
    for (std::size_t i = 0; i < n; ++i)
      u[i * d + j] = (static_cast<double>(stratum[i]) + rng.uniform()) / static_cast<double>(n);
  }
  return u;
}

void map_unit_sample(std::span<const double> nominal, const ToleranceCase& c,
                     const Eigen::MatrixXd& L, std::span<const double> u,
                     std::vector<double>& values) {
  const auto k = static_cast<Eigen::Index>(c.tolerances.size());
  Eigen::VectorXd xi(k);
  for (Eigen::Index i = 0; i < k; ++i) xi(i) = normal_quantile(u[static_cast<std::size_t>(i)]);
  apply_marginals(nominal, c, L * xi, values);
}

MonteCarloPoint replicated_summary(std::span<const double> x, std::span<const double> damping,
                                   std::span<const std::size_t> sizes) {
  MonteCarloPoint p = summarise(x, damping);
  if (p.status == Status::failed) return p;
  std::vector<double> means, stds;
  std::size_t offset = 0;
  for (std::size_t size : sizes) {
    const MonteCarloPoint q = summarise(x.subspan(offset, size), damping.subspan(offset, size));
    offset += size;
    if (q.status == Status::failed) continue;
    means.push_back(q.mean);
    stds.push_back(q.std);
  }
  auto spread = [](const std::vector<double>& v) {
    const double n = static_cast<double>(v.size());
    const double mean = std::accumulate(v.begin(), v.end(), 0.0) / n;
    double ss = 0.0;
    for (double e : v) ss += (e - mean) * (e - mean);
    return std::sqrt(ss / (n - 1.0) / n);
  };
  if (means.size() < 2) {
    p.mean_se = p.std_se = std::numeric_limits<double>::quiet_NaN();
    return p;
  }
  p.mean_se = spread(means);
  p.std_se = spread(stds);
  return p;
}

}  // namespace spinvar
