// The memory check before a study runs: an estimate from the sizes alone, and the limit.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>

#include "spinvar/methods/method_context.hpp"
#include "spinvar/run/sweep.hpp"

namespace spinvar {

std::size_t estimate_memory(const Model& model, const Study& study, int threads) {
  const std::size_t n = model.coordinates();
  const std::size_t ns = study.speeds.size(), nm = study.modes.size();
  const std::size_t nq = study.quantities.size();  // values per mode
  const std::size_t nc = study.cases.size(), nk = study.methods.size();
  const auto nt = static_cast<std::size_t>(std::max(1, threads));
  std::size_t nv = 0;
  for (const auto& c : study.cases) nv += c.tolerances.size();
  bool sensitivities = false;
  std::size_t method_state = 0;
  for (const MethodSpec& m : study.methods) {
    sensitivities |= m.method->needs.sensitivities;
    if (m.method->memory)
      method_state = std::max(method_state, m.method->memory(m.options, ns * nm * nq, nt));
  }
  // The nominal path per speed: the equilibrium, M, C, K (and their reduced forms), the modes
  // with left and right complex eigenvectors of the first-order form; sensitivities per variable.
  const std::size_t per_speed = 8 * (12 * n * n + 32 * n) + 16 * (16 * n * n) + 2048 +
                                (sensitivities ? 8 * 6 * n * nv + 512 : 0);
  // Result rows, with their strings, and the report text (CSV and JSON, about 300 bytes a row),
  // the first-order contributions (one per variable and row).
  const std::size_t rows = nc * nk * ns * nm * nq;
  const std::size_t row_bytes = sizeof(MomentRow) + 64 + 300;
  const std::size_t contributions = sensitivities ? ns * nm * nv : 0;  // nv: over all cases
  const std::size_t contribution_bytes = sizeof(ContributionRow) + 64 + 150;
  const std::size_t nominal_rows = ns * (sizeof(NominalRow) + 8 * (n + 3 * nm) + 300);
  // Per thread: a workspace and the sample being evaluated (its path along the speeds).
  const std::size_t per_thread = (1 << 20) + ns * (8 * (12 * n * n) + 16 * (16 * n * n));
  return ns * per_speed + rows * row_bytes + contributions * contribution_bytes + nominal_rows +
         nt * per_thread + method_state;
}

std::size_t default_memory_limit() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  std::size_t limit = pages > 0 && page > 0
                          ? static_cast<std::size_t>(pages) * static_cast<std::size_t>(page) / 2
                          : std::size_t{1} << 32;
  rlimit r{};
  if (::getrlimit(RLIMIT_AS, &r) == 0 && r.rlim_cur != RLIM_INFINITY)
    limit = std::min(limit, static_cast<std::size_t>(r.rlim_cur) / 10 * 8);
  return limit;
}

}  // namespace spinvar
