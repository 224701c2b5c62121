// A seeded mutation fuzzer over the shipped study and model files, through the whole path of
// `spinvar run`: every mutant is either read or refused with an InputError that names the file
// and where in it; every k-th mutant read goes on through the checks a run makes before any work
// and, shrunk to a few speeds, samples and optimiser evaluations, is run, giving a result whose
// values are finite wherever its status is ok, or a named error. Never a crash, a hang, a leak
// or another exception. Run under ASan and UBSan by scripts/test.sh; the count is
// SPINVAR_FUZZ_INPUTS (default 100000 across the corpus), k is SPINVAR_FUZZ_RUN_EVERY (default
// below; 0 runs none).
#include <algorithm>
#include <boost/json.hpp>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <ctime>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "spinvar/common/errors.hpp"
#include "spinvar/kernel/assembly.hpp"
#include "spinvar/model/plugin.hpp"
#include "spinvar/run/accuracy_run.hpp"
#include "spinvar/run/design_run.hpp"
#include "spinvar/run/sweep.hpp"
#include "spinvar/study/accuracy_study.hpp"
#include "spinvar/study/design_study.hpp"
#include "spinvar/study/model_file.hpp"
#include "spinvar/study/study.hpp"
#include "spinvar/uncertainty/collocation.hpp"
#include "support/scratch.hpp"

namespace spinvar::test {
namespace {

namespace fs = std::filesystem;
namespace json = boost::json;

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Values that break readers: wrong types, extremes, empties, near-misses of names.
const std::vector<std::string> kNasty = {"null",
                                         "true",
                                         "-1",
                                         "0",
                                         "1e308",
                                         "-1e308",
                                         "1e-320",
                                         "1e400",
                                         "3.5",
                                         "2.0",
                                         "\"\"",
                                         "\"x\"",
                                         "\"normal\"",
                                         "\"LD_SLSQP\"",
                                         "\"first_order\"",
                                         "[]",
                                         "{}",
                                         "[1, 2]",
                                         "[[]]",
                                         "{\"a\": 1}",
                                         "9007199254740993",
                                         "-0",
                                         "\"\\u0000\"",
                                         "\"\xff\"",
                                         "18446744073709551616"};
const std::vector<std::string> kKeys = {
    "study",      "plugin",       "model",  "set",       "speeds",     "modes",     "cases",
    "methods",    "kind",         "case",   "design",    "allocate",   "objective", "constraints",
    "optimiser",  "check",        "from",   "to",        "count",      "values",    "relative",
    "absolute",   "min",          "max",    "within",    "mode",       "speed",     "quantity",
    "search",     "outside",      "margin", "algorithm", "starts",     "samples",   "seed",
    "tolerances", "correlations", "name",   "paper",     "parameters", "weight",    "minimise",
    "quantities"};

// Structural mutations on the parsed document, then serialised.
void mutate_value(json::value& v, std::mt19937_64& rng, int depth) {
  std::uniform_int_distribution<int> pick(0, 9);
  auto nasty = [&] {
    return json::parse(
        kNasty[std::uniform_int_distribution<std::size_t>(0, kNasty.size() - 1)(rng)], {},
        {.allow_invalid_utf8 = true});
  };
  if (v.is_object() && !v.as_object().empty() && depth < 8) {
    json::object& o = v.as_object();
    auto it = o.begin();
    std::advance(it, std::uniform_int_distribution<std::size_t>(0, o.size() - 1)(rng));
    switch (pick(rng)) {
      case 0:
        o.erase(it);
        return;
      case 1:
        o[kKeys[std::uniform_int_distribution<std::size_t>(0, kKeys.size() - 1)(rng)]] = nasty();
        return;
      case 2:
        it->value() = nasty();
        return;
      default:
        mutate_value(it->value(), rng, depth + 1);
        return;
    }
  }
  if (v.is_array() && !v.as_array().empty() && depth < 8) {
    json::array& a = v.as_array();
    const std::size_t i = std::uniform_int_distribution<std::size_t>(0, a.size() - 1)(rng);
    switch (pick(rng)) {
      case 0:
        a.erase(a.begin() + static_cast<std::ptrdiff_t>(i));
        return;
      case 1:
        a.push_back(a[i]);
        return;
      case 2:
        a[i] = nasty();
        return;
      default:
        mutate_value(a[i], rng, depth + 1);
        return;
    }
  }
  if (v.is_number() && pick(rng) < 5) {
    const double d = v.to_number<double>();
    const double factors[] = {-1.0, 0.0, 10.0, 1e-6, 1e6, 0.5, 1.0000001};
    v = d * factors[std::uniform_int_distribution<int>(0, 6)(rng)];
    return;
  }
  v = nasty();
}

// Byte-level mutations on the text.
std::string mutate_text(std::string s, std::mt19937_64& rng) {
  if (s.empty()) return "{";
  std::uniform_int_distribution<std::size_t> at(0, s.size() - 1);
  switch (std::uniform_int_distribution<int>(0, 5)(rng)) {
    case 0:
      s[at(rng)] = static_cast<char>(std::uniform_int_distribution<int>(0, 255)(rng));
      break;
    case 1:
      s.erase(at(rng), std::uniform_int_distribution<std::size_t>(1, 16)(rng));
      break;
    case 2: {
      const std::size_t a = at(rng), n = std::uniform_int_distribution<std::size_t>(1, 64)(rng);
      s.insert(at(rng), s.substr(a, n));
      break;
    }
    case 3:
      s.resize(at(rng));
      break;
    case 4:
      s.insert(at(rng),
               std::string(1, "{}[],:\"\\0e-+."[std::uniform_int_distribution<int>(0, 13)(rng)]));
      break;
    default:
      s += s.substr(at(rng));
      break;
  }
  return s;
}

std::size_t env_count(const char* name, std::size_t fallback) {
  if (const char* e = std::getenv(name); e && *e) return std::stoul(e);
  return fallback;
}

// The size a run is shrunk to: enough to pass through every step, small enough for thousands.
constexpr std::size_t kSpeeds = 3, kCases = 2, kPoints = 2, kSettings = 6, kSamples = 16;
constexpr int kEvaluations = 4, kLevel = 2;

// Every k-th mutant read is run. About 1 in 8 inputs is read, so of 100000 inputs some 400
// run in a Release build (8 s, 20 ms a run), some 80 under the sanitizers (55 s, 0.7 s a run).
#if defined(__SANITIZE_ADDRESS__) || !defined(NDEBUG)
constexpr std::size_t kRunEvery = 160;
constexpr double kSlowBuild = 10.0;  // the sanitizer and debug builds run slower
#else
constexpr std::size_t kRunEvery = 30;
constexpr double kSlowBuild = 1.0;
#endif
// A shrunk run that takes more CPU time than this is reported. One that takes more wall time
// than the watchdog's limit aborts the test, naming the input (a hang); the wall time of a run
// can be many times its CPU time on a loaded machine.
constexpr double kRunSeconds = 5.0 * kSlowBuild;
constexpr double kHangSeconds = 120.0 * kSlowBuild;

double cpu_now() {
  timespec ts{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Plugins and their models as `spinvar run` makes them (assembled_model with the model file's
// options), kept by name and options, failures too: the mutants ask for the same few again.
class Models {
 public:
  explicit Models(std::vector<fs::path> search) : reg_(std::move(search)) {}

  std::shared_ptr<const Model> get(const std::string& plugin, const OptionValues& options) {
    auto [it, fresh] = models_.try_emplace({plugin, options});
    if (fresh) try {
        it->second.model = std::make_shared<const Model>(assembled_model(load(plugin), options));
      } catch (...) {
        it->second.error = std::current_exception();
      }
    if (it->second.error) std::rethrow_exception(it->second.error);
    return it->second.model;
  }

 private:
  std::shared_ptr<const ModelPlugin> load(const std::string& name) {
    auto [it, fresh] = plugins_.try_emplace(name);
    if (fresh) try {
        it->second.plugin = reg_.load(name);
      } catch (...) {
        it->second.error = std::current_exception();
      }
    if (it->second.error) std::rethrow_exception(it->second.error);
    return it->second.plugin;
  }

  struct Plugin {
    std::shared_ptr<const ModelPlugin> plugin;
    std::exception_ptr error;
  };
  struct Built {
    std::shared_ptr<const Model> model;
    std::exception_ptr error;
  };
  PluginRegistry reg_;
  std::map<std::string, Plugin> plugins_;
  std::map<std::pair<std::string, OptionValues>, Built> models_;
};

// A study as read, with the model its reader asked for.
struct Read {
  std::shared_ptr<const Model> model;
  std::optional<Study> sweep;
  std::optional<AccuracyStudy> accuracy;
  std::optional<DesignStudy> design;
  const StudyHeader& header() const {
    if (sweep) return *sweep;
    if (accuracy) return *accuracy;
    return *design;
  }
};

// Reads a study file as `spinvar run` does.
Read read_study(const fs::path& file, Models& models) {
  Read r;
  const ParametersOf parameters_of = [&](const std::string& name, const OptionValues& options) {
    r.model = models.get(name, options);
    return r.model->parameters();
  };
  const StudyDocument document = read_study_document(file);
  if (document.kind == "accuracy")
    r.accuracy = load_accuracy_study(document, parameters_of);
  else if (document.kind != "sweep")
    r.design = load_design_study(document, parameters_of);
  else
    r.sweep = load_study(document, parameters_of);
  return r;
}

// Reads a model file of `plugin` as `spinvar modal PLUGIN --model FILE` does.
void read_model(const fs::path& file, const std::string& plugin, Models& models) {
  const OptionValues options = load_model_options(file);
  std::shared_ptr<const Model> model;
  try {
    model = models.get(plugin, options);
  } catch (const std::invalid_argument& e) {
    throw InputError(file.string(), "options", e.what());
  }
  load_model_file(file, plugin, model->parameters());
}

// "" when `e` names one of `files` and where in it, else what is wrong.
std::string unnamed(const InputError& e, const std::vector<std::string>& files) {
  const std::string what = e.what();
  const bool names_file = std::any_of(files.begin(), files.end(), [&](const std::string& f) {
    return what.rfind(f + ": ", 0) == 0;
  });
  // Where in it, unless the error is about the file as a whole.
  const bool whole = what.find("not valid JSON") != std::string::npos ||
                     what.find("top level") != std::string::npos ||
                     what.find("is empty") != std::string::npos ||
                     what.find("within the memory limit") != std::string::npos;
  const bool missing = what.find("missing field") != std::string::npos ||
                       what.find("unknown key") != std::string::npos;
  const bool located =
      !e.json_path().empty() || whole || missing || what.find(" at line ") != std::string::npos;
  return names_file && located ? "" : "not named by file and field: " + what;
}

// At most n (>= 2) of v, evenly spread, the first and the last among them, in order.
template <class T>
std::vector<T> few(const std::vector<T>& v, std::size_t n) {
  if (v.size() <= n) return v;
  std::vector<T> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(v[i * (v.size() - 1) / (n - 1)]);
  return out;
}

// A method with its run shrunk: few samples, a low collocation level.
MethodSpec small_method(const MethodSpec& m) {
  const std::string_view name = m.name();
  if (name == "monte_carlo" || name == "latin_hypercube") {
    SamplingOptions o = m.options_as<SamplingOptions>();
    o.samples = std::min(o.samples, kSamples);
    return method_spec(name, o);
  }
  if (name == "quasi_monte_carlo")  // its options type is the method's own: read anew
    return method_spec_from_json(name, json::object{{"samples", kSamples}, {"scramblings", 2}});
  if (name == "collocation") {
    CollocationOptions o = m.options_as<CollocationOptions>();
    o.level = std::min(o.level, kLevel);
    return method_spec(name, o);
  }
  return m;
}

Study small(const Study& s) {
  Study t = s;
  t.speeds = few(s.speeds, kSpeeds);
  t.cases = few(s.cases, kCases);
  for (MethodSpec& m : t.methods) m = small_method(m);
  return t;
}

AccuracyStudy small(const AccuracyStudy& s) {
  AccuracyStudy t = s;
  t.points = few(s.points, kPoints);
  t.settings = few(s.settings, kSettings);
  for (AccuracySetting& a : t.settings) a.spec = small_method(a.spec);
  t.reference.tolerance = std::max(t.reference.tolerance, 1e-2);  // the loosest allowed
  t.reference.max_intervals = std::min<std::size_t>(t.reference.max_intervals, 2);
  t.reference.max_evaluations = std::min(t.reference.max_evaluations, 200.0);
  return t;
}

DesignStudy small(const DesignStudy& s) {
  DesignStudy t = s;
  OptimiserOptions& o = t.problem.optimiser;
  o.starts = 1;
  o.max_evaluations = std::min(o.max_evaluations, kEvaluations);
  o.max_seconds = 0;  // a time limit would make the result depend on the machine
  t.check.samples = std::min(t.check.samples, kSamples);
  t.problem.objective.speeds = few(t.problem.objective.speeds, kSpeeds);
  for (ConstraintSpec& c : t.problem.constraints) {
    c.speeds = few(c.speeds, kSpeeds);
    c.search = few(c.search, 2 * kSpeeds);
  }
  return t;
}

bool finite(double x) { return std::isfinite(x); }
std::string at_speed(double w, int mode) {
  std::ostringstream s;
  s << " at " << w << " rad/s, mode " << mode;
  return s.str();
}

// "" when every value is finite where its status is ok and the result has the rows asked for;
// else the first that is not.
// The quantities a method gives rows for: the closed form only the damped frequency.
std::size_t quantities_of(const MethodSpec& m, const std::vector<Quantity>& qs) {
  if (!m.method->frequency_only) return qs.size();
  return std::count(qs.begin(), qs.end(), Quantity::frequency);
}

std::string broken(const StudyResult& r, const Study& s) {
  std::size_t per_speed = 0;
  for (const MethodSpec& m : s.methods) per_speed += quantities_of(m, s.quantities);
  const std::size_t rows = s.cases.size() * per_speed * s.speeds.size() * s.modes.size();
  if (r.rows.size() != rows || r.nominal.size() != s.speeds.size())
    return "sweep: " + std::to_string(r.rows.size()) + " rows of " + std::to_string(rows);
  for (const NominalRow& n : r.nominal)
    for (std::size_t m = 0; m < n.mode_status.size(); ++m)
      if (n.mode_status[m] == Status::ok &&
          !(finite(n.frequencies[m]) && finite(n.damping_ratios[m])))
        return "nominal" + at_speed(n.speed, s.modes[m] + 1) + ": not finite, status ok";
  for (const MomentRow& row : r.rows)
    if (row.status == Status::ok && !(finite(row.mean) && finite(row.std) && row.std >= 0 &&
                                      finite(row.mean_se) && finite(row.std_se)))
      return row.method + at_speed(row.speed, row.mode) + ": mean " + std::to_string(row.mean) +
             ", std " + std::to_string(row.std) + ", status ok";
  return "";
}

std::string broken(const AccuracyResult& r, const AccuracyStudy& s) {
  const std::size_t nm = s.modes.size();
  std::size_t per_point = 0;
  for (const AccuracySetting& a : s.settings) per_point += nm * quantities_of(a.spec, s.quantities);
  if (r.references.size() != s.points.size() * nm * s.quantities.size() ||
      r.rows.size() != s.points.size() * per_point)
    return "accuracy: " + std::to_string(r.rows.size()) + " rows";
  for (const AccuracyReference& ref : r.references)
    if (ref.status == Status::ok &&
        !(finite(ref.mean) && finite(ref.std) && finite(ref.mean_error) && finite(ref.std_error)))
      return "reference" + at_speed(ref.speed, ref.mode) + ": not finite, status ok";
  for (const AccuracyRow& row : r.rows) {
    if (row.status != Status::ok) continue;
    if (!(finite(row.mean) && finite(row.std)))
      return row.method + at_speed(row.speed, row.mode) + ": not finite, status ok";
    // Its errors are against the reference: finite when that is ok too.
    const AccuracyReference& ref = r.references[row.point * nm + (&row - r.rows.data()) % nm];
    if (ref.status == Status::ok && !(finite(row.mean_error) && finite(row.std_error)))
      return row.method + at_speed(row.speed, row.mode) + ": error not finite, status ok";
  }
  return "";
}

std::string broken(const DesignEvaluation& e, const std::string& what) {
  if (e.status != Status::ok) return "";
  if (!finite(e.objective)) return what + ": objective not finite, status ok";
  for (const ConstraintValue& c : e.constraints)
    if (!finite(c.value)) return what + ": constraint value not finite, status ok";
  return "";
}

std::string broken(const DesignStudyResult& r) {
  for (const std::string& b :
       {broken(r.result.start, "start"), broken(r.result.optimum, "optimum")})
    if (!b.empty()) return b;
  // What NLopt was handed: finite numbers; a design without values is written NaN in the
  // history, where the row says it failed (infeasible, violated by kViolated).
  for (const HistoryRow& h : r.result.history)
    if (!finite(h.max_violation) ||
        (!finite(h.objective) && (h.feasible || h.max_violation < detail::kViolated)))
      return "history: an objective not finite in a row that did not fail";
  for (const auto* profile : {&r.profile_start, &r.profile_optimum})
    for (const ProfilePoint& p : *profile)
      if (p.status == Status::ok && !(finite(p.frequency) && finite(p.std)))
        return "profile" + at_speed(p.speed, r.profile_mode + 1) + ": not finite, status ok";
  for (const CheckPoint& c : r.check.points)
    if (c.status == Status::ok && !(finite(c.mean) && finite(c.std) && finite(c.first_order_std)))
      return "check" + at_speed(c.speed, c.mode + 1) + ": not finite, status ok";
  return "";
}

// What the runs did.
struct Tally {
  std::size_t runs = 0, refused_at_check = 0, too_big = 0, refused_in_run = 0, results = 0;
  std::map<std::string, std::size_t> by_kind, by_plugin;  // of the results
  double seconds = 0.0;
};

// The messages of the design run's documented std::invalid_argument (optimise.hpp,
// design_evaluation.hpp), which `spinvar run` reports as an InputError naming the study file.
bool documented_design_error(const std::string& what) {
  for (const char* start : {"algorithm '", "constraints[", "OptimiserOptions.",
                            "EquilibriumOptions.", "no design variables"})
    if (what.rfind(start, 0) == 0) return true;
  return false;
}

// A study that was read, through what `spinvar run` does next: the checks before any work on
// the study as read, then a run of it shrunk. "" when it gives a result or a named error.
std::string run_read(const Read& r, const std::vector<std::string>& files, Tally& t) {
  const Model& model = *r.model;
  auto result = [&](const std::string& kind, const std::string& broke) {
    if (broke.empty()) ++t.results, ++t.by_kind[kind], ++t.by_plugin[model.name()];
    return broke;
  };
  try {
    if (r.sweep) {
      // run_study's checks of what the model cannot give, on the study as read: with a memory
      // limit of a byte, a study that passes them is refused at the memory check that follows.
      RunOptions probe;
      probe.threads = 1;
      probe.memory_limit = 1;
      try {
        run_study(model, *r.sweep, probe);
        return "run_study ran within a memory limit of one byte";
      } catch (const InputError& e) {
        if (std::string(e.what()).find("within the memory limit") == std::string::npos) {
          ++t.refused_at_check;
          return unnamed(e, files);
        }
      }
      if (estimate_memory(model, *r.sweep, 1) > default_memory_limit()) {  // refused so too
        ++t.too_big;
        return "";
      }
      const Study s = small(*r.sweep);
      RunOptions ro;
      ro.threads = 1;
      return result("sweep", broken(run_study(model, s, ro), s));
    }
    if (r.accuracy) {
      // What run_accuracy_study checks before any work.
      r.accuracy->reference.validate();
      try {
        check_accuracy_study(*r.accuracy, model);
      } catch (const InputError& e) {
        ++t.refused_at_check;
        return unnamed(e, files);
      }
      model.check_parameters(r.accuracy->parameters);
      const AccuracyStudy s = small(*r.accuracy);
      AccuracyRunOptions ao;
      ao.threads = 1;
      return result("accuracy", broken(run_accuracy_study(model, s, ao), s));
    }
    try {
      check_design_study(*r.design, model);
    } catch (const InputError& e) {
      ++t.refused_at_check;
      return unnamed(e, files);
    }
    DesignRunOptions dro;
    dro.threads = 1;
    try {
      return result("design", broken(run_design_study(model, small(*r.design), dro)));
    } catch (const std::invalid_argument& e) {
      ++t.refused_in_run;
      return documented_design_error(e.what())
                 ? ""
                 : std::string("run_design_study: not a documented error: ") + e.what();
    }
  } catch (const InputError& e) {
    // After the checks: still an input error, as long as it says which file.
    ++t.refused_in_run;
    const std::string what = e.what();
    return std::any_of(files.begin(), files.end(),
                       [&](const std::string& f) { return what.rfind(f + ": ", 0) == 0; })
               ? ""
               : "a run's InputError without the file: " + what;
  }
}

// Aborts the test, naming the input, when a run takes longer than `limit` seconds: a hang
// would otherwise end only at ctest's timeout, without saying which input.
class Watchdog {
 public:
  explicit Watchdog(double limit) : limit_(limit), thread_([this] { watch(); }) {}
  ~Watchdog() {
    {
      const std::lock_guard<std::mutex> lock(m_);
      done_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  Watchdog(const Watchdog&) = delete;
  Watchdog& operator=(const Watchdog&) = delete;

  void start(std::string input) {
    {
      const std::lock_guard<std::mutex> lock(m_);
      input_ = std::move(input);
      deadline_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(limit_));
      running_ = true;
    }
    cv_.notify_all();
  }
  void finish() {
    const std::lock_guard<std::mutex> lock(m_);
    running_ = false;
  }

 private:
  using Clock = std::chrono::steady_clock;
  void watch() {
    std::unique_lock<std::mutex> lock(m_);
    while (!done_) {
      if (running_ && Clock::now() >= deadline_) {
        std::cerr << "fuzz: a run took over " << limit_ << " s (a hang); the input:\n"
                  << input_ << std::endl;
        std::abort();
      }
      if (running_)
        cv_.wait_until(lock, deadline_);
      else
        cv_.wait(lock);
    }
  }
  const double limit_;
  std::mutex m_;
  std::condition_variable cv_;
  std::string input_;
  Clock::time_point deadline_;
  bool running_ = false, done_ = false;
  std::thread thread_;  // last: starts once the rest is made
};

// A sweep of a plugin's model file: what a model mutant is run through.
std::string model_run_study(const std::string& plugin) {
  struct Setting {
    const char *speeds, *modes, *tolerance;
  };
  static const std::map<std::string, Setting> kSettings = {
      {"double_pendulum", {"[1, 4, 8]", "[1, 2]", "L2"}},
      {"governor", {"[5, 12, 20]", "[1]", "c"}},
      {"rotating_chain", {"[0.5, 2, 3.5]", "[1, 2]", "length_1"}}};
  const Setting& s = kSettings.at(plugin);
  return std::string(R"({"study": "model_run", "plugin": ")") + plugin +
         R"(", "model": "mutant.json", "speeds": {"values": )" + s.speeds + R"(}, "modes": )" +
         s.modes + R"(, "cases": [{"name": "T", "tolerances": {")" + s.tolerance +
         R"(": {"relative": 0.03}}}], "methods": ["first_order", "analytic", "second_order",
         {"monte_carlo": {"samples": 16, "seed": 3}}, {"collocation": {"level": 2}}]})";
}

}  // namespace

TEST_CASE("fuzzed study and model files: read or refused by name, run, never a crash", "[fuzz]") {
  Models models({std::string(SPINVAR_BINARY_DIR) + "/plugins"});

  // The corpus: every shipped study and model, in a fixed order.
  struct Source {
    std::string kind, plugin, text;
  };
  std::vector<fs::path> paths;
  for (const char* folder : {"studies", "models"})
    for (const auto& e : fs::directory_iterator(fs::path(SPINVAR_SOURCE_DIR) / folder))
      if (e.path().extension() == ".json") paths.push_back(e.path());
  std::sort(paths.begin(), paths.end());
  std::vector<Source> corpus;
  for (const fs::path& p : paths) {
    const std::string text = read(p);
    corpus.push_back({p.parent_path().filename().string(),
                      std::string(json::parse(text).as_object().at("plugin").as_string()), text});
  }
  REQUIRE(corpus.size() >= 10);

  const Scratch dir;
  // Model files are read from the study's folder: give the mutants the shipped ones to find.
  fs::create_directories(dir.dir() / "models");
  for (const char* name : {"governor", "double_pendulum", "rotating_chain"})
    fs::copy_file(fs::path(SPINVAR_SOURCE_DIR) / "models" / (std::string(name) + ".json"),
                  dir.dir() / "models" / (std::string(name) + ".json"));
  fs::create_directories(dir.dir() / "studies");
  const fs::path file = dir.dir() / "studies" / "mutant.json";
  std::map<std::string, fs::path> model_runs;  // plugin: its sweep of the mutant model file
  for (const char* name : {"governor", "double_pendulum", "rotating_chain"}) {
    model_runs[name] = dir.dir() / "studies" / ("model_run_" + std::string(name) + ".json");
    std::ofstream(model_runs[name], std::ios::binary) << model_run_study(name);
  }

  std::mt19937_64 rng(20261213);
  const std::size_t n = env_count("SPINVAR_FUZZ_INPUTS", 100000);
  const std::size_t every = env_count("SPINVAR_FUZZ_RUN_EVERY", kRunEvery);
  std::size_t read_ok = 0, refused = 0, model_mutants = 0, refused_at_plugin = 0;
  std::map<std::string, std::size_t> read_by_plugin;
  Tally tally;
  Watchdog watchdog(kHangSeconds);
  std::vector<std::string> bad;  // inputs whose outcome broke the rules, for the report
  for (std::size_t i = 0; i < n && bad.size() < 5; ++i) {
    const Source& source = corpus[i % corpus.size()];
    const bool model_file = source.kind == "models";
    std::string mutant;
    if (i % 3 == 2) {
      mutant = mutate_text(source.text, rng);
    } else {
      json::value doc = json::parse(source.text);
      const int rounds = std::uniform_int_distribution<int>(1, 3)(rng);
      for (int k = 0; k < rounds; ++k) mutate_value(doc, rng, 0);
      // Most mutants keep their plugin, so that they reach the fields after it (the parameters
      // of a model file, everything of a study).
      if (std::uniform_int_distribution<int>(0, 7)(rng) != 0 && doc.is_object())
        doc.as_object()["plugin"] = source.plugin;
      mutant = json::serialize(doc);
    }
    { std::ofstream(file, std::ios::binary | std::ios::trunc) << mutant; }
    model_mutants += model_file;
    std::optional<Read> study;
    try {
      if (model_file)
        read_model(file, source.plugin, models);
      else
        study = read_study(file, models);
      ++read_ok;
      ++read_by_plugin[source.plugin];
    } catch (const InputError& e) {
      ++refused;
      refused_at_plugin += model_file && e.json_path() == "plugin";
      if (const std::string b = unnamed(e, {file.string()}); !b.empty())
        bad.push_back(b + "\n  input: " + mutant.substr(0, 400));
      continue;
    } catch (const std::exception& e) {
      bad.push_back(std::string("not an InputError: ") + e.what() +
                    "\n  input: " + mutant.substr(0, 400));
      continue;
    }
    if (every == 0 || read_ok % every != 0) continue;

    // The run: a model file through a sweep of it, a study as it is.
    ++tally.runs;
    watchdog.start(mutant);
    const double c0 = cpu_now();
    std::string b;
    try {
      if (model_file) {
        const fs::path& run = model_runs.at(source.plugin);
        try {
          study = read_study(run, models);
        } catch (const InputError& e) {
          ++tally.refused_at_check;  // the model file's values do not fit the study
          b = unnamed(e, {run.string(), file.string()});
        }
        if (study) b = run_read(*study, {run.string(), file.string()}, tally);
      } else {
        b = run_read(*study, {file.string(), study->header().model.string()}, tally);
      }
    } catch (const std::exception& e) {
      b = std::string("run: not an InputError: ") + e.what();
    }
    watchdog.finish();
    const double seconds = cpu_now() - c0;
    tally.seconds += seconds;
    if (b.empty() && seconds > kRunSeconds)
      b = "run: took " + std::to_string(seconds) + " s of CPU time, more than " +
          std::to_string(kRunSeconds);
    if (!b.empty()) bad.push_back(b + "\n  input: " + mutant.substr(0, 600));
  }
  UNSCOPED_INFO(tally.runs << " runs: " << tally.results << " results, " << tally.refused_at_check
                           << " refused at the checks, " << tally.refused_in_run << " in the run, "
                           << tally.too_big << " too big; " << tally.seconds << " s of CPU time");
  for (const auto& b : bad) UNSCOPED_INFO(b);
  CHECK(bad.empty());
  CHECK(read_ok + refused >= n);
  // Both kinds of outcome happen: the fuzzer is not only producing garbage.
  CHECK(read_ok > n / 100);
  CHECK(refused > n / 2);
  // Model mutants mostly get past their plugin to the parameters.
  CHECK(refused_at_plugin < model_mutants / 4);
  // Every plugin's files are read, the rotating chain's too.
  for (const char* name : {"governor", "double_pendulum", "rotating_chain"})
    CHECK(read_by_plugin[name] > n / 1000);
  // The runs reach a result of every kind, with every plugin.
  if (tally.runs >= 30) {
    for (const char* kind : {"sweep", "accuracy", "design"}) CHECK(tally.by_kind[kind] > 0);
    for (const char* name : {"governor", "double_pendulum", "rotating_chain"})
      CHECK(tally.by_plugin[name] > 0);
  }
}

// What the fuzzer found: the shipped robust-design study with its objective's band scaled by a
// million ran its first analysis along 14 million continuation points, for hours and out of
// memory; it is refused on reading, naming continuation_step.
TEST_CASE("a design study with a continuation path of millions of points is refused on reading",
          "[fuzz]") {
  Models models({std::string(SPINVAR_BINARY_DIR) + "/plugins"});
  const Scratch dir;
  fs::create_directories(dir.dir() / "models");
  fs::create_directories(dir.dir() / "studies");
  fs::copy_file(fs::path(SPINVAR_SOURCE_DIR) / "models" / "governor.json",
                dir.dir() / "models" / "governor.json");
  json::value doc =
      json::parse(read(fs::path(SPINVAR_SOURCE_DIR) / "studies" / "governor_min_variance.json"));
  json::object& speeds = doc.at("objective").at("speeds").as_object();
  const fs::path file = dir.dir() / "studies" / "far.json";
  for (const double to : {1e4, 1.4e7}) {
    speeds["to"] = to;
    std::ofstream(file, std::ios::binary | std::ios::trunc) << json::serialize(doc);
    if (to == 1e4) {
      CHECK_NOTHROW(read_study(file, models));  // 10000 steps of 1 rad/s: the most there may be
      continue;
    }
    try {
      read_study(file, models);
      FAIL("read");
    } catch (const InputError& e) {
      CHECK(e.file() == file.string());
      CHECK(e.json_path() == "continuation_step");
      CHECK_THAT(e.what(), Catch::Contains("at most 10000 continuation steps"));
    }
  }
}

// What the fuzzer found: above about 1e15 rad/s a step of min_speed_step no longer moves the
// speed (the spacing of doubles is coarser), so where every step from the stable branch was
// refused (1e160 rad/s, where the pendulum's forces overflow) the path from rest halved its step
// to that and stalled: an accuracy study with a point at 1e308 rad/s never ended.
TEST_CASE("a sweep far beyond any equilibrium ends with a status at every speed", "[fuzz]") {
  Models models({std::string(SPINVAR_BINARY_DIR) + "/plugins"});
  const Scratch dir;
  const fs::path file = dir.write("far.json", R"({"study": "far", "plugin": "double_pendulum",
      "speeds": {"values": [1, 1e16, 1e160, 1e308]}, "modes": [1, 2],
      "cases": [{"name": "T", "tolerances": {"L1": {"relative": 0.03}}}],
      "methods": ["first_order", {"monte_carlo": {"samples": 8, "seed": 1}}]})");
  const Read r = read_study(file, models);
  Watchdog watchdog(kHangSeconds);
  watchdog.start("far.json");
  RunOptions ro;
  ro.threads = 1;
  const StudyResult res = run_study(*r.model, *r.sweep, ro);
  watchdog.finish();
  CHECK(broken(res, *r.sweep).empty());
  REQUIRE(res.nominal.size() == 4);
  CHECK(res.nominal[0].status == Status::ok);
  for (std::size_t i : {2, 3}) CHECK(res.nominal[i].status != Status::ok);
}

}  // namespace spinvar::test
