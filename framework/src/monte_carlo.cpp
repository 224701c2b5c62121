#include "spinvar/monte_carlo.hpp"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <numbers>
#include <stdexcept>

#include "spinvar/linearisation.hpp"
#include "spinvar/modal.hpp"
#include "splitmix.hpp"

namespace spinvar {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

void MonteCarloOptions::validate() const {
  if (samples < 2) throw std::invalid_argument("Monte Carlo needs at least 2 samples");
}

void apply_marginals(std::span<const double> nominal, const ToleranceCase& c,
                     const Eigen::VectorXd& z, std::vector<double>& values) {
  values.assign(nominal.begin(), nominal.end());
  const auto k = static_cast<Eigen::Index>(c.tolerances.size());
  for (Eigen::Index i = 0; i < k; ++i) {
    const Tolerance& t = c.tolerances[static_cast<std::size_t>(i)];
    double delta;
    if (t.distribution == Distribution::normal) {
      delta = standard_deviation(t) * z(i);
    } else {
      const double u = 0.5 * std::erfc(-z(i) / std::numbers::sqrt2);
      delta = t.half_width * (2.0 * u - 1.0);
    }
    values[t.parameter] += delta;
  }
}

void draw_sample(std::span<const double> nominal, const ToleranceCase& c, const Eigen::MatrixXd& L,
                 std::uint64_t seed, std::uint64_t index, std::vector<double>& values) {
  detail::SplitMix mix{seed};
  detail::SplitMix rng{mix.next() ^ (index * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull)};
  const auto k = static_cast<Eigen::Index>(c.tolerances.size());
  Eigen::VectorXd xi(k);
  for (Eigen::Index i = 0; i < k; i += 2) {
    // Box-Muller: two independent normals per pair of uniforms.
    const double r = std::sqrt(-2.0 * std::log(rng.uniform()));
    const double a = 2.0 * std::numbers::pi * rng.uniform();
    xi(i) = r * std::cos(a);
    if (i + 1 < k) xi(i + 1) = r * std::sin(a);
  }
  apply_marginals(nominal, c, L * xi, values);
}

MonteCarloPoint summarise(std::span<const double> x, std::span<const double> zeta) {
  MonteCarloPoint p;
  double sum = 0.0, zsum = 0.0;
  long n = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::isnan(x[i])) {
      ++p.failures;
      continue;
    }
    sum += x[i];
    zsum += zeta[i];
    ++n;
  }
  p.evaluations = n;
  if (n < 2) {
    p.status = Status::failed;
    p.mean = p.std = p.mean_se = p.std_se = p.damping_ratio = kNaN;
    return p;
  }
  const double mean = sum / static_cast<double>(n);
  double m2 = 0.0, m4 = 0.0;
  for (double v : x) {
    if (std::isnan(v)) continue;
    const double d = (v - mean) * (v - mean);
    m2 += d;
    m4 += d * d;
  }
  const double nd = static_cast<double>(n);
  const double var = m2 / (nd - 1.0);
  m4 /= nd;
  p.mean = mean;
  p.std = std::sqrt(var);
  p.mean_se = std::sqrt(var / nd);
  // Var(s^2) ~ (mu4 - sigma^4 (n-3)/(n-1)) / n, and se(s) = se(s^2) / (2 s).
  const double var_s2 = std::max(0.0, (m4 - var * var * (nd - 3.0) / (nd - 1.0)) / nd);
  p.std_se = p.std > 0 ? std::sqrt(var_s2) / (2.0 * p.std) : 0.0;
  p.damping_ratio = zsum / nd;
  p.status = p.failures > 0 ? Status::partial : Status::ok;
  return p;
}

bool evaluate_sample(const Model& model, Workspace& ws, std::span<const double> p,
                     std::span<const double> speeds, std::span<const int> modes,
                     const EquilibriumOptions& eq, std::span<double> frequency,
                     std::span<double> damping) {
  try {
    model.check_parameters(p);
  } catch (const std::invalid_argument&) {
    return false;
  }
  const std::size_t nm = modes.size();
  const std::vector<Equilibrium> path = follow_equilibrium(model, ws, p, speeds, eq);
  ModalResult previous;
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    ModalResult mr = modal_analysis(linearise(path[i]));
    if (path[i].status != Status::ok || mr.status != Status::ok) continue;
    if (!previous.modes.empty()) track_modes(previous, mr);
    for (std::size_t m = 0; m < nm; ++m) {
      const auto mi = static_cast<std::size_t>(modes[m]);
      if (mi >= mr.modes.size() || mr.modes[mi].status != Status::ok) continue;
      frequency[i * nm + m] = mr.modes[mi].frequency;
      damping[i * nm + m] = mr.modes[mi].damping_ratio;
    }
    previous = std::move(mr);
  }
  return true;
}

void SampleValues::point(std::size_t i, std::size_t m, std::vector<double>& x,
                         std::vector<double>& z) const {
  x.resize(samples);
  z.resize(samples);
  for (std::size_t s = 0; s < samples; ++s) {
    x[s] = frequency[(s * speeds + i) * modes + m];
    z[s] = damping[(s * speeds + i) * modes + m];
  }
}

SampleValues evaluate_samples(const Model& model, std::size_t n, const DrawDesign& draw,
                              std::span<const double> speeds, std::span<const int> modes,
                              const EquilibriumOptions& eq,
                              const std::function<void(std::size_t, std::size_t)>& progress) {
  SampleValues v;
  v.samples = n;
  v.speeds = speeds.size();
  v.modes = modes.size();
  const std::size_t block = v.speeds * v.modes;
  v.frequency.assign(n * block, kNaN);
  v.damping.assign(n * block, kNaN);
  tbb::enumerable_thread_specific<Workspace> workspaces;
  std::atomic<std::size_t> done{0};
  std::mutex progress_mutex;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4), [&](const auto& range) {
    Workspace& ws = workspaces.local();
    std::vector<double> p;
    for (std::size_t s = range.begin(); s != range.end(); ++s) {
      draw(s, p);
      evaluate_sample(model, ws, p, speeds, modes, eq,
                      std::span<double>(v.frequency).subspan(s * block, block),
                      std::span<double>(v.damping).subspan(s * block, block));
      const std::size_t k = ++done;
      if (progress && (k % 100 == 0 || k == n)) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(k, n);
      }
    }
  });
  return v;
}

MonteCarloResult monte_carlo(const Model& model, std::span<const double> nominal,
                             std::span<const double> speeds, std::span<const int> modes,
                             const ToleranceCase& c, const MonteCarloOptions& opt,
                             const EquilibriumOptions& eq) {
  opt.validate();
  const Eigen::MatrixXd L = correlation_factor(c);
  const SampleValues v = evaluate_samples(
      model, opt.samples,
      [&](std::size_t s, std::vector<double>& p) { draw_sample(nominal, c, L, opt.seed, s, p); },
      speeds, modes, eq, opt.progress);
  MonteCarloResult r;
  r.samples = opt.samples;
  r.points.assign(speeds.size(), std::vector<MonteCarloPoint>(modes.size()));
  std::vector<double> x, z;
  for (std::size_t i = 0; i < speeds.size(); ++i)
    for (std::size_t m = 0; m < modes.size(); ++m) {
      v.point(i, m, x, z);
      r.points[i][m] = summarise(x, z);
    }
  return r;
}

}  // namespace spinvar
