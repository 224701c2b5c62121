// Google Benchmark timings of the double pendulum study (paper section 4): one first-order
// point, one modal analysis with sensitivities, one Monte Carlo sample, and the whole study at
// one and two threads; and of the governor (paper section 4, Fig. 9: two closed loops, three
// coordinates, one degree of freedom): one first-order point, one Monte Carlo sample, and the
// four paper studies (spring, damping, mass, length) at two threads, and at one thread with
// SPINVAR_BENCH_SLOW=1 (it takes about four minutes more). A summary against the targets and
// the paper's timing tables is printed at the end.
//
//   cmake -S . -B build && cmake --build build -j2 --target spinvar_bench  # and the plugins
//   ./build/spinvar_bench                          # all of it (the studies take a while)
//   ./build/spinvar_bench --benchmark_filter=Point  # any Google Benchmark flag works
//   SPINVAR_BENCH_SLOW=1 ./build/spinvar_bench     # also the governor studies at one thread
//
// The plugins come from PluginRegistry::default_search_path() (SPINVAR_PLUGIN_PATH, then
// <binary dir>/plugins); the study files from $SPINVAR_SOURCE_DIR/studies, else
// <binary dir>/../studies.
#include "benchmarks/bench.hpp"
#include "support/malloc_counter.hpp"  // defines malloc: in this one source of the program

namespace spinvar::bench {
namespace {

// Forwards to the reporter --benchmark_format asks for and keeps the runs for the summary.
class Recorder : public benchmark::BenchmarkReporter {
 public:
  explicit Recorder(std::unique_ptr<benchmark::BenchmarkReporter> inner)
      : inner_(std::move(inner)) {}
  bool ReportContext(const Context& c) override {
    inner_->SetOutputStream(&GetOutputStream());
    inner_->SetErrorStream(&GetErrorStream());
    return inner_->ReportContext(c);
  }
  void ReportRuns(const std::vector<Run>& runs) override {
    inner_->ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.error_occurred) continue;
      // Keyed by the family name (with the capture name) and the arguments; with repetitions
      // the mean wins over the single repetitions.
      const std::string key =
          r.run_name.function_name + (r.run_name.args.empty() ? "" : "/" + r.run_name.args);
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name != "mean") continue;
      if (r.run_type == Run::RT_Iteration && means_.count(key)) continue;
      if (r.run_type == Run::RT_Aggregate) means_.insert(key);
      runs_[key] = r;
    }
  }
  void Finalize() override { inner_->Finalize(); }

  const Run* find(const std::string& key) const {
    auto it = runs_.find(key);
    return it == runs_.end() ? nullptr : &it->second;
  }
  // Real time per iteration in seconds.
  std::optional<double> seconds(const std::string& key) const {
    const Run* r = find(key);
    if (!r) return std::nullopt;
    return r->GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(r->time_unit);
  }
  std::optional<double> counter(const std::string& key, const std::string& name) const {
    const Run* r = find(key);
    if (!r) return std::nullopt;
    auto it = r->counters.find(name);
    if (it == r->counters.end()) return std::nullopt;
    return it->second.value;
  }

 private:
  std::unique_ptr<benchmark::BenchmarkReporter> inner_;
  std::map<std::string, Run> runs_;
  std::set<std::string> means_;
};

// The display reporter Google Benchmark's own main would make (flags read before Initialize
// strips them).
std::unique_ptr<benchmark::BenchmarkReporter> make_display_reporter(int argc, char** argv,
                                                                    bool* console) {
  std::string format = "console";
  bool tabular = false;
  std::optional<bool> color;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* flag) -> std::optional<std::string> {
      const std::string f = std::string(flag) + "=";
      if (a.rfind(f, 0) == 0) return a.substr(f.size());
      return std::nullopt;
    };
    if (auto v = value("--benchmark_format")) format = *v;
    if (auto v = value("--benchmark_counters_tabular")) tabular = *v == "true" || *v == "1";
    if (auto v = value("--benchmark_color")) {
      if (*v == "true" || *v == "yes" || *v == "1") color = true;
      if (*v == "false" || *v == "no" || *v == "0") color = false;
    }
  }
  *console = format == "console";
  if (format == "json") return std::make_unique<benchmark::JSONReporter>();
  int opts = benchmark::ConsoleReporter::OO_None;
  if (color.value_or(isatty(STDOUT_FILENO) != 0)) opts |= benchmark::ConsoleReporter::OO_Color;
  if (tabular) opts |= benchmark::ConsoleReporter::OO_Tabular;
  return std::make_unique<benchmark::ConsoleReporter>(
      static_cast<benchmark::ConsoleReporter::OutputOptions>(opts));
}

void print_summary(const Recorder& rec, std::FILE* out) {
  auto cell = [](std::optional<double> v, double scale, int digits) {
    return v ? fixed(*v * scale, digits) : std::string("-");
  };
  auto line = [&](const std::string& what, const std::string& value, const std::string& unit,
                  const std::string& versus) {
    std::fprintf(out, "%-48s %12s %-5s %s\n", what.c_str(), value.c_str(), unit.c_str(),
                 versus.c_str());
  };
  auto vs_target = [](std::optional<double> v, double target, const char* unit) {
    if (!v) return std::string();
    return "target " + fixed(target, 0) + " " + unit + " (" + fixed(*v / target, 2) + "x)";
  };

  std::fprintf(out, "\nSummary (real time; nproc %ld)\n", sysconf(_SC_NPROCESSORS_ONLN));
  std::fprintf(out, "%s\n", std::string(100, '-').c_str());
  for (const char* name : {"deflected_5rad_s", "below_critical_2rad_s"}) {
    const auto t = rec.seconds(std::string("BM_FirstOrderPoint/") + name);
    line(std::string("first-order point, ") + name, cell(t, 1e6, 2), "us",
         vs_target(t ? std::optional<double>(*t * 1e6) : std::nullopt, kTargetPointMicros, "us"));
  }
  for (const char* name : {"deflected_5rad_s", "below_critical_2rad_s"}) {
    const auto t = rec.seconds(std::string("BM_ModalWithSensitivities/") + name);
    line(std::string("modal + 4 sensitivities, ") + name, cell(t, 1e6, 2), "us", "");
  }
  double predicted = 0.0;
  bool all_cases = true;
  for (const char* name : {"T3", "T6", "T12"}) {
    const std::string key = std::string("BM_MonteCarloSample/") + name;
    const auto t = rec.seconds(key);
    const auto per_point =
        t ? std::optional<double>(*t / static_cast<double>(kSpeeds)) : std::nullopt;
    line(std::string("Monte Carlo sample, ") + name, cell(t, 1e3, 3), "ms",
         "per (sample, speed) point " + cell(per_point, 1e6, 2) + " us, " +
             vs_target(per_point ? std::optional<double>(*per_point * 1e6) : std::nullopt,
                       kTargetMonteCarloPointMicros, "us"));
    if (t)
      predicted += 3000.0 * *t;
    else
      all_cases = false;
  }
  if (all_cases)
    line("  => 3 x 3000 samples, one thread", fixed(predicted, 2), "s",
         "(prediction from the above)");

  std::optional<double> study[3];
  for (int th : {1, 2}) {
    const std::string key = "BM_PaperStudy/threads:" + std::to_string(th);
    study[th] = rec.seconds(key);
    line("paper study, threads=" + std::to_string(th), cell(study[th], 1.0, 2), "s",
         vs_target(study[th], kTargetStudySeconds, "s"));
    const auto fo = rec.counter(key, "first_order_s");
    const auto mc = rec.counter(key, "monte_carlo_s");
    const auto ratio = rec.counter(key, "mc/fo");
    line("  first order / Monte Carlo (StudyResult)", cell(fo, 1.0, 4) + " / " + cell(mc, 1.0, 2),
         "s", "paper " + fixed(kPaperFirstOrder) + " s / " + fixed(kPaperMonteCarlo, 0) + " s");
    line("  Monte Carlo / first order time ratio", cell(ratio, 1.0, 1), "",
         "paper " + fixed(kPaperRatio, 0) +
             (ratio ? " (" + fixed(*ratio / kPaperRatio, 2) + "x the paper's)" : std::string()));
  }
  line("speedup, threads=1 / threads=2",
       study[1] && study[2] ? fixed(*study[1] / *study[2], 2) : "-", "x", "ideal 2");

  std::fprintf(out, "%s\n", std::string(100, '-').c_str());
  std::fprintf(out, "governor (closed loops, 3 coordinates, 1 degree of freedom)\n");
  for (const char* name : {"near_critical_12rad_s", "fast_25rad_s"}) {
    const auto t = rec.seconds(std::string("BM_GovernorFirstOrderPoint/") + name);
    line(std::string("first-order point, ") + name, cell(t, 1e6, 2), "us",
         vs_target(t ? std::optional<double>(*t * 1e6) : std::nullopt, kTargetGovernorPointMicros,
                   "us"));
  }
  {
    const auto t = rec.seconds("BM_GovernorMonteCarloSample/spring_T3");
    const auto per_point =
        t ? std::optional<double>(*t / static_cast<double>(kGovernorSpeeds)) : std::nullopt;
    line("Monte Carlo sample, spring_T3", cell(t, 1e3, 3), "ms",
         "per (sample, speed) point " + cell(per_point, 1e6, 2) + " us, " +
             vs_target(per_point ? std::optional<double>(*per_point * 1e6) : std::nullopt,
                       kTargetGovernorMonteCarloPointMicros, "us"));
    if (t)
      line("  => 4 x 3 x 3000 samples, one thread", fixed(4 * 3 * 3000.0 * *t, 2), "s",
           "(prediction from spring_T3)");
  }
  std::optional<double> governor[3];
  for (int th : {1, 2}) {
    const std::string key = "BM_GovernorPaperStudy/threads:" + std::to_string(th);
    governor[th] = rec.seconds(key);
    if (th == 1 && !governor[th]) {
      line("paper study (4 studies), threads=1", "-", "s",
           slow_runs() ? "" : "not run: set SPINVAR_BENCH_SLOW=1 (about 4 min)");
      continue;
    }
    line("paper study (4 studies), threads=" + std::to_string(th), cell(governor[th], 1.0, 2), "s",
         vs_target(governor[th], kTargetGovernorStudySeconds, "s"));
    const auto fo = rec.counter(key, "first_order_s");
    const auto mc = rec.counter(key, "monte_carlo_s");
    const auto ratio = rec.counter(key, "mc/fo");
    line("  first order / Monte Carlo (summed)", cell(fo, 1.0, 4) + " / " + cell(mc, 1.0, 2), "s",
         "paper " + fixed(kPaperGovernorFirstOrder) + " s / " + fixed(kPaperGovernorMonteCarlo, 0) +
             " s");
    line("  Monte Carlo / first order time ratio (summed)", cell(ratio, 1.0, 1), "",
         "paper " + fixed(kPaperGovernorRatio, 0) +
             (ratio ? " (" + fixed(*ratio / kPaperGovernorRatio, 2) + "x the paper's)"
                    : std::string()));
  }
  if (governor[1])
    line("speedup, threads=1 / threads=2",
         governor[2] ? fixed(*governor[1] / *governor[2], 2) : "-", "x", "ideal 2");
  std::fprintf(out, "%s\n", std::string(100, '-').c_str());
  std::fprintf(out, "first-order point against design variables: t = a + b N, N = 1..12\n");
  for (const char* plugin : {"double_pendulum", "governor"}) {
    // Least squares over the N that ran.
    double sn = 0, st = 0, snn = 0, snt = 0, count = 0;
    for (int N = 1; N <= 12; ++N) {
      const auto t =
          rec.seconds(std::string("BM_FirstOrderVariables_") + plugin + "/" + std::to_string(N));
      if (!t) continue;
      sn += N;
      st += *t;
      snn += N * N;
      snt += N * *t;
      count += 1;
    }
    if (count < 2) continue;
    const double b = (count * snt - sn * st) / (count * snn - sn * sn), a = (st - b * sn) / count;
    const auto residual = rec.seconds(std::string("BM_ResidualPass_") + plugin);
    line(std::string(plugin) + ": slope b per variable", fixed(b * 1e6, 3), "us",
         "a = " + fixed(a * 1e6, 2) + " us; one residual pass " + cell(residual, 1e6, 3) + " us" +
             (residual ? " (b = " + fixed(b / *residual, 2) + " passes)" : std::string()));
  }
  std::fprintf(out, "scalar types, one 6-seed kernel pass of the double pendulum\n");
  for (const char* name :
       {"BM_KernelScalar_lean8_double_constants", "BM_KernelScalar_lean8_lean_constants",
        "BM_KernelScalar_eigen_fixed36", "BM_KernelScalar_eigen_dynamic",
        "BM_KernelScalar_jet6_double_constants", "BM_KernelScalar_jet6_jet_constants",
        "BM_KernelScalar_jet8_double_constants"}) {
    const auto t = rec.seconds(name);
    if (t) line(name, fixed(*t * 1e6, 3), "us", "");
  }
  std::fprintf(out, "%s\n", std::string(100, '-').c_str());
}

}  // namespace

}  // namespace spinvar::bench

using namespace spinvar::bench;

int main(int argc, char** argv) {
  bool console = true;
  Recorder recorder(make_display_reporter(argc, argv, &console));
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  std::string error;
  if (!env(&error))
    std::fprintf(stderr, "spinvar_bench: cannot load plugin '%s': %s\n", kPlugin, error.c_str());
  if (!env<GovernorEnv>(&error))
    std::fprintf(stderr, "spinvar_bench: cannot load plugin '%s': %s\n", kGovernor, error.c_str());
  std::fflush(stdout);
  benchmark::RunSpecifiedBenchmarks(&recorder);
  benchmark::Shutdown();
  std::cout.flush();
  // With a machine-readable format on stdout, the summary goes to stderr.
  print_summary(recorder, console ? stdout : stderr);
  return 0;
}
