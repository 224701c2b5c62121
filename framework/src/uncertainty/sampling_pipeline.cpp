#include "spinvar/uncertainty/sampling_pipeline.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <numeric>
#include <stdexcept>

#include "common/parallel.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/tracking.hpp"
#include "spinvar/common/contract.hpp"
#include "spinvar/common/errors.hpp"

namespace spinvar {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// What a sample keeps from one speed (and one sample) to the next, so that a warm workspace
// evaluates a sample without allocating.
struct SampleScratch {
  EquilibriumOptions options;
  TrackedPathState path;
};

}  // namespace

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

void Moments::add(double x, double damping, bool lost) {
  if (std::isnan(x)) {
    ++failures;
    if (lost) ++untracked;
    return;
  }
  // Welford's update with the third and fourth central sums (Pebay 2008, eqs. 2.1-2.3).
  const double n1 = static_cast<double>(n);
  ++n;
  const double nd = static_cast<double>(n);
  const double delta = x - mean;
  const double dn = delta / nd;
  const double dn2 = dn * dn;
  const double term = delta * dn * n1;
  mean += dn;
  m4 += term * dn2 * (nd * nd - 3.0 * nd + 3.0) + 6.0 * dn2 * m2 - 4.0 * dn * m3;
  m3 += term * dn * (nd - 2.0) - 3.0 * dn * m2;
  m2 += term;
  zeta += damping;
  if (damping >= 1.0) ++overdamped;
}

void Moments::merge(const Moments& b) {
  failures += b.failures;
  untracked += b.untracked;
  if (b.n == 0) return;
  if (n == 0) {
    const std::int64_t f = failures, u = untracked;
    *this = b;
    failures = f;
    untracked = u;
    return;
  }
  overdamped += b.overdamped;
  // Pairwise combination (Chan, Golub and LeVeque 1979; Pebay 2008, eqs. 3.1-3.3).
  const double na = static_cast<double>(n), nb = static_cast<double>(b.n);
  const double nd = na + nb;
  const double delta = b.mean - mean;
  const double d2 = delta * delta;
  const double ab = na * nb;
  const double m4_new = m4 + b.m4 + d2 * d2 * ab * (na * na - ab + nb * nb) / (nd * nd * nd) +
                        6.0 * d2 * (na * na * b.m2 + nb * nb * m2) / (nd * nd) +
                        4.0 * delta * (na * b.m3 - nb * m3) / nd;
  const double m3_new = m3 + b.m3 + d2 * delta * ab * (na - nb) / (nd * nd) +
                        3.0 * delta * (na * b.m2 - nb * m2) / nd;
  m2 += b.m2 + d2 * ab / nd;
  m3 = m3_new;
  m4 = m4_new;
  mean += delta * nb / nd;
  n += b.n;
  zeta += b.zeta;
}

MonteCarloPoint summarise(const Moments& m) {
  MonteCarloPoint p;
  p.evaluations = static_cast<long>(m.n);
  p.failures = static_cast<long>(m.failures);
  p.overdamped = static_cast<long>(m.overdamped);
  p.untracked = static_cast<long>(m.untracked);
  if (m.n < 2) {
    p.status = Status::failed;
    p.mean = p.std = p.mean_se = p.std_se = p.damping_ratio = kNaN;
    return p;
  }
  const double nd = static_cast<double>(m.n);
  const double var = std::max(0.0, m.m2) / (nd - 1.0);
  const double m4 = std::max(0.0, m.m4) / nd;
  p.mean = m.mean;
  p.std = std::sqrt(var);
  p.mean_se = std::sqrt(var / nd);
  // Var(s^2) ~ (mu4 - sigma^4 (n-3)/(n-1)) / n, and se(s) = se(s^2) / (2 s).
  const double var_s2 = std::max(0.0, (m4 - var * var * (nd - 3.0) / (nd - 1.0)) / nd);
  p.std_se = p.std > 0 ? std::sqrt(var_s2) / (2.0 * p.std) : 0.0;
  p.damping_ratio = m.zeta / nd;
  p.status = m.failures > 0 ? Status::partial : Status::ok;
  return p;
}

double MonteCarloPoint::overdamped_fraction() const {
  const long all = evaluations + failures;
  return all > 0 ? static_cast<double>(overdamped) / static_cast<double>(all) : 0.0;
}

double MonteCarloPoint::failed_fraction() const {
  const long all = evaluations + failures;
  return all > 0 ? static_cast<double>(failures) / static_cast<double>(all) : 0.0;
}

double MonteCarloPoint::tracking_failed_fraction() const {
  const long all = evaluations + failures;
  return all > 0 ? static_cast<double>(untracked) / static_cast<double>(all) : 0.0;
}

MonteCarloPoint summarise(std::span<const double> x, std::span<const double> zeta) {
  Moments m;
  for (std::size_t i = 0; i < x.size(); ++i) m.add(x[i], zeta[i]);
  return summarise(m);
}

std::size_t SampleLayout::samples() const {
  return std::accumulate(segments.begin(), segments.end(), std::size_t{0});
}

std::uint64_t SampleLayout::blocks() const {
  std::uint64_t b = 0;
  for (std::size_t s : segments) b += (s + block - 1) / block;
  return b;
}

SampleReduction SampleReduction::start(std::size_t points, bool replicated) {
  SampleReduction r;
  r.replicated = replicated;
  r.pooled.assign(points, Moments{});
  if (replicated) {
    r.replicate.assign(points, Moments{});
    r.means.assign(points, Moments{});
    r.stds.assign(points, Moments{});
  }
  return r;
}

MonteCarloPoint SampleReduction::point(std::size_t j) const {
  MonteCarloPoint p = summarise(pooled[j]);
  if (!replicated || p.status == Status::failed) return p;
  const Moments& a = means[j];
  const Moments& b = stds[j];
  if (a.n < 2) {
    p.mean_se = p.std_se = kNaN;
    return p;
  }
  const double k = static_cast<double>(a.n);
  p.mean_se = std::sqrt(std::max(0.0, a.m2) / (k - 1.0) / k);
  p.std_se = std::sqrt(std::max(0.0, b.m2) / (k - 1.0) / k);
  return p;
}

namespace {

// Blocks in flight per thread: enough to keep every thread busy while the fold waits for the
// oldest block.
constexpr std::size_t kBlocksPerThread = 2;

// One block of samples on its way through the pipeline.
struct Block {
  std::size_t first = 0, size = 0;
  bool last_of_segment = false;
  bool complete = false;
  std::vector<Moments> moments;
};

}  // namespace

std::size_t reduction_memory(std::size_t points, bool replicated, std::size_t threads) {
  const std::size_t in_flight = kBlocksPerThread * std::max<std::size_t>(1, threads);
  const std::size_t folded = (replicated ? 4 : 1) * points * sizeof(Moments);
  const std::size_t scratch = 2 * points * sizeof(double) + 4096;  // per thread
  return folded + in_flight * (points * sizeof(Moments) + sizeof(Block)) +
         std::max<std::size_t>(1, threads) * scratch;
}

bool reduce_samples(const Model& model, const SampleLayout& layout, const DrawDesign& draw,
                    std::span<const double> speeds, std::span<const int> modes,
                    const EquilibriumOptions& eq, SampleReduction& state,
                    const SamplingControl& control, std::span<const Quantity> quantities) {
  const std::size_t nq = quantities.size();
  const std::size_t values = speeds.size() * modes.size(), points = values * nq;
  // The natural frequency only where it is asked for.
  const bool natural = quantity_index(quantities, Quantity::natural_frequency) < nq;
  const std::uint64_t total = layout.blocks();
  const std::size_t samples = layout.samples();
  assert(state.pooled.size() == points && layout.block > 0 && state.blocks <= total);
  auto stopped = [&] { return control.stop && control.stop->load(std::memory_order_relaxed); };

  // The block cursor: segment, offset in it and global index of the next block's first sample,
  // moved past the blocks already folded.
  std::size_t segment = 0, offset = 0, first = 0;
  for (std::uint64_t b = 0; b < state.blocks; ++b) {
    while (offset == layout.segments[segment]) ++segment, offset = 0;
    const std::size_t size = std::min(layout.block, layout.segments[segment] - offset);
    offset += size;
    first += size;
  }
  std::uint64_t next = state.blocks;
  bool broken = false;  // a block was abandoned: nothing after it may be folded
  tbb::enumerable_thread_specific<Workspace> workspaces;
  const std::size_t threads = static_cast<std::size_t>(tbb::this_task_arena::max_concurrency());
  const char input_turn = 0, output_turn = 0;
  const tbb::filter<void, void> stages =
      // Blocks travel as raw pointers: TBB hands a pointer over in its own storage, where a
      // smart pointer would be moved through memory ThreadSanitizer cannot see synchronised.
      tbb::make_filter<void, Block*>(tbb::filter_mode::serial_in_order,
                                     [&](tbb::flow_control& fc) -> Block* {
                                       const detail::InsideFork inside;
                                       const detail::InTurn turn(&input_turn);
                                       if (next == total || stopped()) {
                                         fc.stop();
                                         return nullptr;
                                       }
                                       while (offset == layout.segments[segment])
                                         ++segment, offset = 0;
                                       auto* b = new Block;
                                       b->first = first;
                                       b->size = std::min(layout.block,
                                                          layout.segments[segment] - offset);
                                       offset += b->size;
                                       first += b->size;
                                       b->last_of_segment = offset == layout.segments[segment];
                                       ++next;
                                       detail::happens_before(b);
                                       return b;
                                     }) &
      tbb::make_filter<Block*, Block*>(
          tbb::filter_mode::parallel,
          [&](Block* b) {
            const detail::InsideFork inside;
            detail::happens_after(b);
            Workspace& ws = workspaces.local();
            std::vector<double> p, f(values), z(values), wn(natural ? values : 0);
            std::vector<unsigned char> lost(values);
            b->moments.assign(points, Moments{});
            for (std::size_t s = b->first; s != b->first + b->size; ++s) {
              if (stopped()) {  // incomplete: abandoned
                detail::happens_before(b);
                return b;
              }
              draw(s, p);
              std::fill(f.begin(), f.end(), kNaN);
              std::fill(z.begin(), z.end(), kNaN);
              std::fill(wn.begin(), wn.end(), kNaN);
              std::fill(lost.begin(), lost.end(), 0);
              evaluate_sample(model, ws, p, speeds, modes, eq, f, z, lost, wn);
              for (std::size_t j = 0; j < values; ++j)
                for (std::size_t q = 0; q < nq; ++q)
                  b->moments[j * nq + q].add(
                      quantity_value(quantities[q], f[j], z[j], natural ? wn[j] : kNaN), z[j],
                      lost[j] != 0);
            }
            b->complete = true;
            detail::happens_before(b);
            return b;
          }) &
      tbb::make_filter<Block*, void>(tbb::filter_mode::serial_in_order, [&](Block* token) {
        const detail::InsideFork inside;
        const detail::InTurn turn(&output_turn);
        detail::happens_after(token);
        const std::unique_ptr<Block> b(token);
        if (broken || !b->complete) {
          broken = true;
          return;
        }
        for (std::size_t j = 0; j < points; ++j) {
          state.pooled[j].merge(b->moments[j]);
          if (!state.replicated) continue;
          state.replicate[j].merge(b->moments[j]);
          if (!b->last_of_segment) continue;
          const MonteCarloPoint r = summarise(state.replicate[j]);
          if (r.status != Status::failed) {
            state.means[j].add(r.mean, 0.0);
            state.stds[j].add(r.std, 0.0);
          }
          state.replicate[j] = Moments{};
        }
        ++state.blocks;
        state.samples += b->size;
        if (control.folded) control.folded(state);
        if (control.progress) control.progress(state.samples, samples);
      });
  detail::fork();
  tbb::parallel_pipeline(kBlocksPerThread * threads, stages);
  detail::joined();
  return !broken && state.blocks == total;
}

bool evaluate_sample(const Model& model, Workspace& ws, std::span<const double> p,
                     std::span<const double> speeds, std::span<const int> modes,
                     const EquilibriumOptions& eq, std::span<double> frequency,
                     std::span<double> damping, std::span<unsigned char> untracked,
                     std::span<double> natural) {
  try {
    model.check_parameters(p);
  } catch (const std::invalid_argument&) {
    return false;
  }
  const std::size_t nm = modes.size();
  // Only what the sample reports: frequencies and damping ratios, no sensitivities.
  SampleScratch& s = ws.sample.get<SampleScratch>();
  s.options = eq;
  s.options.reduced_tangent = true;
  // The sample's own path from rest: no tangents of the other speeds are kept.
  TrackedPath path(model, ws, p, s.options, ModalDetail::frequencies, &s.path);
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    path.advance(speeds[i]);
    const Equilibrium& e = path.equilibrium();
    const ModalResult& mr = path.modal();
    if (mr.status != Status::ok || e.status != Status::ok) continue;
    for (std::size_t m = 0; m < nm; ++m) {
      const auto mi = static_cast<std::size_t>(modes[m]);
      if (mi >= mr.modes.size()) continue;
      if (path.tracking_lost()) {  // which mode is which is not known: no value
        if (!untracked.empty()) untracked[i * nm + m] = 1;
        continue;
      }
      // An overdamped mode has damped frequency 0; a mode at the bifurcation its small one.
      const Status st = mr.modes[mi].status;
      if (st != Status::ok && st != Status::overdamped && st != Status::near_bifurcation) continue;
      frequency[i * nm + m] = mr.modes[mi].frequency;
      damping[i * nm + m] = mr.modes[mi].damping_ratio;
      if (!natural.empty()) natural[i * nm + m] = mr.modes[mi].natural_frequency;
    }
  }
  return true;
}

}  // namespace spinvar
