#include "spinvar/uncertainty/sampling.hpp"

#include <boost/math/special_functions/erf.hpp>
#include <boost/random/sobol.hpp>
#include <cmath>
#include <iterator>
#include <numbers>
#include <stdexcept>
#include <string>

#include "common/splitmix.hpp"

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

// A seeded permutation of 0..l-1 evaluated at i: Kensler's hash (Pixar technical memo 13-01,
// 2013), a chain of bijections of the low bits below the mask, walked until it lands below l.
std::uint32_t permute(std::uint32_t i, std::uint32_t l, std::uint32_t p) {
  std::uint32_t w = l - 1;
  w |= w >> 1;
  w |= w >> 2;
  w |= w >> 4;
  w |= w >> 8;
  w |= w >> 16;
  do {
    i ^= p;
    i *= 0xe170893du;
    i ^= p >> 16;
    i ^= (i & w) >> 4;
    i ^= p >> 8;
    i *= 0x0929eb3fu;
    i ^= p >> 23;
    i ^= (i & w) >> 1;
    i *= 1u | p >> 27;
    i *= 0x6935fa69u;
    i ^= (i & w) >> 11;
    i *= 0x74dcb303u;
    i ^= (i & w) >> 2;
    i *= 0x9e501cc3u;
    i ^= (i & w) >> 2;
    i *= 0xc860a3dfu;
    i &= w;
    i ^= i >> 5;
  } while (i >= l);
  return static_cast<std::uint32_t>((static_cast<std::uint64_t>(i) + p) % l);
}

double radical_inverse(std::uint64_t i, unsigned base) {
  double f = 1.0, r = 0.0;
  while (i > 0) {
    f /= base;
    r += f * static_cast<double>(i % base);
    i /= base;
  }
  return r;
}

constexpr unsigned kPrimes[] = {2,  3,  5,  7,  11, 13, 17, 19, 23, 29, 31, 37, 41,
                                43, 47, 53, 59, 61, 67, 71, 73, 79, 83, 89, 97};

}  // namespace

void halton_point(std::uint64_t i, std::uint64_t seed, std::span<double> u) {
  detail::SplitMix rotation{seed};
  for (std::size_t j = 0; j < u.size(); ++j) {
    const double shift = static_cast<double>(rotation.next() >> 11) * 0x1.0p-53;
    double v = radical_inverse(i, kPrimes[j % std::size(kPrimes)]) + shift;
    v -= std::floor(v);
    u[j] = v;
  }
}

double normal_quantile(double u) { return -std::numbers::sqrt2 * boost::math::erfc_inv(2.0 * u); }

std::size_t sobol_max_dimension() { return boost::random::default_sobol_table::max_dimension; }

std::vector<double> sobol_points(std::size_t n, std::size_t d, std::uint64_t seed) {
  if (d == 0 || d > sobol_max_dimension())
    throw std::invalid_argument("sobol_points: dimension " + std::to_string(d) + " outside 1.." +
                                std::to_string(sobol_max_dimension()));
  std::vector<double> u(n * d);
  for (std::size_t i = 0; i < n; ++i) sobol_point(i, seed, std::span<double>(u).subspan(i * d, d));
  return u;
}

void sobol_point(std::size_t i, std::uint64_t seed, std::span<double> u) {
  const std::size_t d = u.size();
  if (d == 0 || d > sobol_max_dimension())
    throw std::invalid_argument("sobol_point: dimension " + std::to_string(d) + " outside 1.." +
                                std::to_string(sobol_max_dimension()));
  // Boost's engine leaves out the origin, point 0 of the sequence: its state k gives point k + 1.
  Sobol32 engine(d);
  if (i > 0) engine.seed(static_cast<std::uint32_t>(i - 1));
  for (std::size_t j = 0; j < d; ++j) {
    detail::SplitMix rng{stream_seed(seed, j)};
    const auto scramble = static_cast<std::uint32_t>(rng.next() >> 32);
    const std::uint32_t x = i == 0 ? 0u : static_cast<std::uint32_t>(engine());
    u[j] = (static_cast<double>(owen_scramble(x, scramble)) + 0.5) / kTwoTo32;
  }
}

std::vector<double> latin_hypercube_points(std::size_t n, std::size_t d, std::uint64_t seed) {
  std::vector<double> u(n * d);
  for (std::size_t i = 0; i < n; ++i)
    latin_hypercube_point(i, n, seed, std::span<double>(u).subspan(i * d, d));
  return u;
}

void latin_hypercube_point(std::size_t i, std::size_t n, std::uint64_t seed, std::span<double> u) {
  if (n == 0 || n > 0xFFFFFFFFull || i >= n)
    throw std::invalid_argument("latin_hypercube_point: point " + std::to_string(i) + " of " +
                                std::to_string(n) + " (n must be below 2^32)");
  for (std::size_t j = 0; j < u.size(); ++j) {
    const std::uint64_t s = stream_seed(seed, j);
    detail::SplitMix key{s ^ 0x5851F42D4C957F2Dull};
    const auto stratum = permute(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(n),
                                 static_cast<std::uint32_t>(key.next() >> 32));
    // The stream's i-th uniform: SplitMix is a counter, so it is reached directly.
    detail::SplitMix jitter{s + static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ull};
    u[j] = (static_cast<double>(stratum) + jitter.uniform()) / static_cast<double>(n);
  }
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
  // The same fold as the sampling methods', one replicate at a time.
  SampleReduction r = SampleReduction::start(1, true);
  std::size_t offset = 0;
  for (std::size_t size : sizes) {
    Moments m;
    for (std::size_t s = offset; s < offset + size; ++s) m.add(x[s], damping[s]);
    offset += size;
    r.pooled[0].merge(m);
    const MonteCarloPoint q = summarise(m);
    if (q.status == Status::failed) continue;
    r.means[0].add(q.mean, 0.0);
    r.stds[0].add(q.std, 0.0);
  }
  return r.point(0);
}

}  // namespace spinvar
