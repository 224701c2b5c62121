// The spinvar command: plugins, describe, modal, run.
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <boost/json.hpp>
#include <boost/program_options.hpp>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "spinvar/accuracy_report.hpp"
#include "spinvar/accuracy_run.hpp"
#include "spinvar/accuracy_study.hpp"
#include "spinvar/checkpoint.hpp"
#include "spinvar/design_report.hpp"
#include "spinvar/design_run.hpp"
#include "spinvar/design_study.hpp"
#include "spinvar/errors.hpp"
#include "spinvar/gradient_check.hpp"
#include "spinvar/linearisation.hpp"
#include "spinvar/modal.hpp"
#include "spinvar/model_check.hpp"
#include "spinvar/plugin.hpp"
#include "spinvar/report.hpp"
#include "spinvar/sensitivity.hpp"
#include "spinvar/study.hpp"
#include "spinvar/sweep.hpp"

namespace po = boost::program_options;
namespace json = boost::json;
using namespace spinvar;

namespace {

constexpr const char* kUsage =
    "usage: spinvar <command> [options]\n"
    "\n"
    "commands:\n"
    "  plugins                 list the model plugins on the plugin path\n"
    "  describe PLUGIN         parameters, units and design variables of a plugin\n"
    "  modal PLUGIN --speed W  equilibrium, eigenvalues, frequencies and sensitivities\n"
    "  run STUDY.json          run a study: CSV, JSON and PNG plots in --out\n"
    "  check PLUGIN [--speed W] checks for plugin authors: parameters, assembly, mass matrix,\n"
    "                          equilibrium, sensitivities against central differences\n"
    "\n"
    "'spinvar <command> --help' describes a command. Plugins are searched in\n"
    "$SPINVAR_PLUGIN_PATH (':'-separated), then in the plugins/ folder beside this program.\n";

struct Usage : std::runtime_error {
  using std::runtime_error::runtime_error;
};

po::variables_map parse(const std::vector<std::string>& args, const po::options_description& opts,
                        const po::positional_options_description& pos) {
  po::variables_map vm;
  try {
    po::store(po::command_line_parser(args).options(opts).positional(pos).run(), vm);
    if (vm.count("help")) return vm;
    po::notify(vm);
  } catch (const po::error& e) {
    throw Usage(e.what());
  }
  return vm;
}

json::value number(double x) { return std::isfinite(x) ? json::value(x) : json::value(nullptr); }

// --speed, checked: finite and non-negative.
double read_speed(const po::variables_map& vm) {
  const double speed = vm["speed"].as<double>();
  if (!std::isfinite(speed) || speed < 0) {
    std::ostringstream got;
    got << speed;
    throw InputError("", "--speed", "expected a finite non-negative speed, got " + got.str());
  }
  return speed;
}

// NAME=VALUE of --set or --option.
std::pair<std::string, double> name_value(const std::string& kv, const std::string& flag) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("", flag, "expected NAME=VALUE, got '" + kv + "'");
  double value = 0;
  std::size_t used = 0;
  try {
    value = std::stod(kv.substr(eq + 1), &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != kv.size() - eq - 1)
    throw InputError("", flag + " " + kv.substr(0, eq),
                     "expected a number, got '" + kv.substr(eq + 1) + "'");
  return {kv.substr(0, eq), value};
}

void add_model_options(po::options_description& opts) {
  opts.add_options()("model", po::value<std::string>(), "model file (options, parameter values)")(
      "option", po::value<std::vector<std::string>>()->composing(),
      "set a structural option NAME=N (after the model file's)")(
      "set", po::value<std::vector<std::string>>()->composing(), "override a parameter NAME=VALUE");
}

// The model a command works on: the plugin with the model file's and --option's options, and
// the parameter values from the plugin's nominals, the model file and --set.
struct Chosen {
  std::unique_ptr<Model> model;
  std::vector<double> values;
};
Chosen choose_model(const PluginRegistry& reg, const std::string& plugin,
                    const po::variables_map& vm) {
  OptionValues options;
  std::string file;
  if (vm.count("model")) {
    file = vm["model"].as<std::string>();
    options = load_model_options(file);
  }
  if (vm.count("option"))
    for (const std::string& kv : vm["option"].as<std::vector<std::string>>()) {
      const auto [name, value] = name_value(kv, "--option");
      if (value != std::floor(value) || std::abs(value) > 1e9)
        throw InputError("", "--option " + name, "expected an integer, got '" + kv + "'");
      options[name] = static_cast<int>(value);
    }
  Chosen c;
  try {
    c.model = std::make_unique<Model>(reg.load(plugin), options);
  } catch (const std::invalid_argument& e) {
    throw InputError(file, file.empty() ? "--option" : "options", e.what());
  }
  c.values = c.model->parameters().nominal();
  if (!file.empty()) c.values = load_model_file(file, plugin, c.model->parameters());
  if (vm.count("set"))
    for (const std::string& kv : vm["set"].as<std::vector<std::string>>()) {
      const auto [name, value] = name_value(kv, "--set");
      set_parameter(c.values, c.model->parameters(), name, value, "", "--set");
    }
  return c;
}

int cmd_plugins(const std::vector<std::string>& args) {
  po::options_description opts("spinvar plugins: list the model plugins on the plugin path");
  opts.add_options()("help,h", "show this help");
  const auto vm = parse(args, opts, {});
  if (vm.count("help")) {
    std::cout << opts;
    return 0;
  }
  const PluginRegistry reg;
  const auto entries = reg.list();
  if (entries.empty()) std::cout << "no plugins found (searched the plugin path)\n";
  int status = 0;
  for (const auto& e : entries) {
    try {
      const auto p = reg.load_file(e.file);
      std::cout << std::left << std::setw(20) << e.name << p->description() << "\n"
                << std::setw(20) << "" << e.file.string() << "\n";
    } catch (const std::exception& ex) {
      // One broken file must not hide the others.
      std::cerr << "spinvar: error: " << ex.what() << "\n";
      status = 1;
    }
  }
  return status;
}

int cmd_describe(const std::vector<std::string>& args) {
  po::options_description opts("spinvar describe PLUGIN: parameters, units, design variables");
  opts.add_options()("help,h", "show this help")("plugin", po::value<std::string>()->required(),
                                                 "plugin name");
  add_model_options(opts);
  po::positional_options_description pos;
  pos.add("plugin", 1);
  const auto vm = parse(args, opts, pos);
  if (vm.count("help")) {
    std::cout << opts;
    return 0;
  }
  const PluginRegistry reg;
  const Chosen chosen = choose_model(reg, vm["plugin"].as<std::string>(), vm);
  const Model& model = *chosen.model;
  std::cout << model.name() << ": " << model.plugin().description() << "\n\n";
  if (!model.plugin().options().empty()) {
    std::cout << "options:\n";
    for (const OptionSpec& o : model.plugin().options())
      std::cout << "  " << std::left << std::setw(14) << o.name << std::setw(6)
                << model.options().at(o.name) << "[" << o.lower << ", " << o.upper << "]  "
                << o.description << "\n";
    std::cout << "\n";
  }
  std::cout << std::left << std::setw(16) << "parameter" << std::setw(10) << "unit" << std::setw(12)
            << "nominal" << std::setw(24) << "range" << std::setw(8) << "design"
            << "description\n";
  for (const Parameter& p : model.parameters().all()) {
    std::ostringstream range;
    range << "[" << p.lower << ", " << p.upper << "]";
    std::cout << std::setw(16) << p.name << std::setw(10) << p.unit << std::setw(12) << p.nominal
              << std::setw(24) << range.str() << std::setw(8) << (p.design ? "yes" : "no")
              << p.description << "\n";
  }
  std::cout << "\ncoordinates:";
  for (const auto& c : model.topology().coordinate_names) std::cout << " " << c;
  std::cout << "\noutputs:";
  for (const auto& c : model.output_names()) std::cout << " " << c;
  std::cout << "\nclosed-form reference: " << (model.plugin().has_reference() ? "yes" : "no")
            << "\n";
  return 0;
}

int cmd_modal(const std::vector<std::string>& args) {
  po::options_description opts(
      "spinvar modal PLUGIN --speed W [--model FILE] [--set NAME=VALUE]... [--json]\n"
      "The stable equilibrium at W (followed from rest), its eigenvalues, frequencies, damping\n"
      "ratios and the frequency sensitivities to every design variable");
  opts.add_options()("help,h", "show this help")("plugin", po::value<std::string>()->required(),
                                                 "plugin name")(
      "speed", po::value<double>()->required(), "driving speed, rad/s")(
      "json", "print JSON instead of text");
  add_model_options(opts);
  po::positional_options_description pos;
  pos.add("plugin", 1);
  const auto vm = parse(args, opts, pos);
  if (vm.count("help")) {
    std::cout << opts;
    return 0;
  }
  const PluginRegistry reg;
  const Chosen chosen = choose_model(reg, vm["plugin"].as<std::string>(), vm);
  const Model& model = *chosen.model;
  const double speed = read_speed(vm);
  const std::vector<double>& p = chosen.values;

  // The stable branch a spinning-up machine reaches.
  Workspace ws;
  const Equilibrium eq = equilibrium_at(model, ws, p, speed);
  const Linearisation lin = linearise(eq);
  const ModalResult modal = modal_analysis(lin);
  const std::vector<std::size_t> vars = model.parameters().design_variables();
  const Sensitivity sens = sensitivities(model, ws, p, speed, eq, lin, modal, vars);
  std::vector<double> out(model.output_names().size());
  if (eq.status != Status::no_equilibrium)
    model.outputs(p, std::span<const double>(eq.q.data(), eq.q.size()), out);

  // Only what is valid for each status: no equilibrium, no modes; a mode that does not
  // oscillate has no damped frequency and no frequency sensitivities; sensitivities only where
  // they were computed.
  const bool found = !without_equilibrium(eq.status);
  const bool analysed = found && modal.status == Status::ok;
  const bool have_sens = analysed && sens.status == Status::ok;
  auto oscillates = [](const Mode& m) {
    return m.status == Status::ok || m.status == Status::near_bifurcation;
  };
  if (vm.count("json")) {
    json::object o;
    o["speed"] = speed;
    o["status"] = std::string(to_string(eq.status));
    if (found) {
      json::object e;
      for (std::size_t i = 0; i < out.size(); ++i) e[model.output_names()[i]] = number(out[i]);
      o["equilibrium"] = e;
      o["stable"] = eq.stable;
    } else {
      o["equilibrium"] = nullptr;
    }
    if (found && !analysed) o["modal_status"] = std::string(to_string(modal.status));
    json::array ms;
    for (std::size_t j = 0; analysed && j < modal.modes.size(); ++j) {
      const Mode& m = modal.modes[j];
      json::object mo;
      mo["status"] = std::string(to_string(m.status));
      mo["eigenvalue"] = json::array{number(m.eigenvalue.real()), number(m.eigenvalue.imag())};
      const bool osc = oscillates(m);
      if (m.status == Status::overdamped)
        mo["eigenvalues"] = json::array{number(m.eigenvalue.real()), number(m.partner.real())};
      mo["frequency"] = osc ? number(m.frequency) : json::value(nullptr);
      mo["natural_frequency"] = osc ? number(m.natural_frequency) : json::value(nullptr);
      mo["damping_ratio"] =
          m.status == Status::unstable ? json::value(nullptr) : number(m.damping_ratio);
      // d frequency / d b (the damped natural frequency), and beside it the sensitivities of
      // the undamped natural frequency |lambda| and of the damping ratio: for oscillating
      // modes only.
      const auto row = static_cast<Eigen::Index>(j);
      if (osc && have_sens && sens.dfrequency.rows() > row) {
        json::object s, sn, sz;
        for (std::size_t k = 0; k < vars.size(); ++k) {
          const auto col = static_cast<Eigen::Index>(k);
          const std::string& name = model.parameters()[vars[k]].name;
          s[name] = number(sens.dfrequency(row, col));
          sn[name] = number(sens.dnatural(row, col));
          sz[name] = number(sens.ddamping(row, col));
        }
        mo["sensitivity"] = s;
        mo["natural_frequency_sensitivity"] = sn;
        mo["damping_ratio_sensitivity"] = sz;
      } else {
        mo["sensitivity"] = nullptr;
        mo["natural_frequency_sensitivity"] = nullptr;
        mo["damping_ratio_sensitivity"] = nullptr;
      }
      ms.push_back(mo);
    }
    o["modes"] = ms;
    std::cout << json::serialize(o) << "\n";
  } else {
    std::cout << std::setprecision(10) << model.name() << " at " << speed
              << " rad/s: " << to_string(eq.status)
              << (eq.switched_branch ? " (after a branch switch)" : "") << "\n";
    if (!found) {
      std::cout << "no equilibrium found: no modes\n";
      return 3;
    }
    std::cout << "equilibrium (" << (eq.stable ? "stable" : "not stable") << "):";
    for (std::size_t i = 0; i < out.size(); ++i)
      std::cout << " " << model.output_names()[i] << " = " << out[i];
    std::cout << "\n";
    if (!analysed) std::cout << "modal analysis: " << to_string(modal.status) << "\n";
    for (std::size_t j = 0; analysed && j < modal.modes.size(); ++j) {
      const Mode& m = modal.modes[j];
      std::cout << "mode " << j + 1 << " [" << to_string(m.status) << "]: ";
      if (m.status == Status::overdamped) {
        std::cout << "real roots " << m.eigenvalue.real() << " and " << m.partner.real()
                  << ", damping ratio " << m.damping_ratio
                  << "; no damped frequency, so no frequency sensitivities\n";
        continue;
      }
      std::cout << "lambda = " << m.eigenvalue.real() << (m.eigenvalue.imag() < 0 ? " - " : " + ")
                << std::abs(m.eigenvalue.imag()) << "i";
      if (!oscillates(m)) {
        std::cout << "\n";
        continue;
      }
      std::cout << ", frequency " << m.frequency << " rad/s, damping ratio " << m.damping_ratio
                << "\n";
      const auto row = static_cast<Eigen::Index>(j);
      if (!have_sens || sens.dfrequency.rows() <= row) {
        std::cout << "  sensitivities: " << to_string(sens.status) << "\n";
        continue;
      }
      std::cout << "  d frequency / d:";
      for (std::size_t k = 0; k < vars.size(); ++k)
        std::cout << " " << model.parameters()[vars[k]].name << " = "
                  << sens.dfrequency(row, static_cast<Eigen::Index>(k));
      std::cout << "\n";
    }
  }
  return without_equilibrium(eq.status) ? 3 : 0;
}

int cmd_check(const std::vector<std::string>& args) {
  po::options_description opts(
      "spinvar check PLUGIN [--speed W] [--model FILE] [--option N=V]... [--set N=V]...\n"
      "Checks for plugin authors: parameters have units and bounds, the mechanism assembles,\n"
      "the mass matrix is symmetric positive definite, the equilibrium at W is found, and the\n"
      "autodiff sensitivities agree with central differences of the whole pipeline");
  opts.add_options()("help,h", "show this help")("plugin", po::value<std::string>()->required(),
                                                 "plugin name")(
      "speed", po::value<double>()->default_value(1.0), "driving speed, rad/s")(
      "tolerance", po::value<double>()->default_value(1e-6), "largest relative error accepted");
  add_model_options(opts);
  po::positional_options_description pos;
  pos.add("plugin", 1);
  const auto vm = parse(args, opts, pos);
  if (vm.count("help")) {
    std::cout << opts;
    return 0;
  }
  const PluginRegistry reg;
  const Chosen chosen = choose_model(reg, vm["plugin"].as<std::string>(), vm);
  const double speed = read_speed(vm);
  const ModelCheck c =
      check_model(*chosen.model, chosen.values, speed, vm["tolerance"].as<double>());
  std::cout << chosen.model->name() << ":\n"
            << c.report() << (c.ok ? "all checks passed" : "FAILED") << "\n";
  return c.ok ? 0 : 1;
}

// The files written, and the plots that could not be drawn: exit status 4 then (the results
// are all there, some plots are not).
int report_written(const std::vector<std::filesystem::path>& files,
                   const std::vector<std::string>& warnings) {
  std::cout << "\nwrote:";
  for (const auto& f : files) std::cout << " " << f.string();
  std::cout << "\n";
  for (const auto& w : warnings)
    std::cerr << "spinvar: warning: results written, but the plots were not drawn: " << w << "\n";
  return warnings.empty() ? 0 : 4;
}

// SIGINT and SIGTERM during a study: the first sets the flag the run checks (a sweep stops
// within a sample and keeps its checkpoint); the handler is then reset, so a second one kills.
std::atomic<bool> g_stop{false};
volatile sig_atomic_t g_signal = 0;

extern "C" void on_stop_signal(int sig) {
  g_signal = sig;
  g_stop.store(true);
}

struct StopSignals {
  struct sigaction old_int {
  }, old_term{};
  StopSignals() {
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
    // A signal ignored on entry (SIGINT of a background job) stays ignored.
    if (old_int.sa_handler == SIG_IGN) sigaction(SIGINT, &old_int, nullptr);
    if (old_term.sa_handler == SIG_IGN) sigaction(SIGTERM, &old_term, nullptr);
  }
  ~StopSignals() {
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
  }
};

int cmd_run(const std::vector<std::string>& args) {
  po::options_description opts(
      "spinvar run STUDY.json [--out DIR] [--threads N]: run a study (schema in "
      "studies/README.md)");
  opts.add_options()("help,h", "show this help")("study", po::value<std::string>()->required(),
                                                 "study file")(
      "out", po::value<std::string>()->default_value("out"), "output folder")(
      "threads", po::value<int>()->default_value(0), "worker threads (0: all cores)")(
      "no-plots", "skip the PNG plots")("quiet,q", "no progress lines on stderr")(
      "resume", "continue from the checkpoint DIR/.<study>.checkpoint of an interrupted run")(
      "max-memory", po::value<double>(),
      "refuse a run estimated above this many MiB "
      "(default: half the physical memory)");
  po::positional_options_description pos;
  pos.add("study", 1);
  const auto vm = parse(args, opts, pos);
  if (vm.count("help")) {
    std::cout << opts;
    return 0;
  }
  const int threads = vm["threads"].as<int>();
  if (threads < 0) throw InputError("", "--threads", "expected a non-negative integer");
  const PluginRegistry reg;
  std::shared_ptr<const Model> model;
  const ParametersOf parameters_of = [&](const std::string& name, const OptionValues& options) {
    model = std::make_shared<const Model>(reg.load(name), options);
    return model->parameters();
  };
  const std::string file = vm["study"].as<std::string>();
  const std::string kind = study_kind(file);
  if (kind == "accuracy") {
    const AccuracyStudy study = load_accuracy_study(file, parameters_of);
    AccuracyRunOptions ao;
    ao.threads = threads;
    if (!vm.count("quiet"))
      ao.progress = [](const std::string& s) { std::cerr << "spinvar: " << s << "\n"; };
    const AccuracyResult result = run_accuracy_study(*model, study, ao);
    std::vector<std::string> warnings;
    ReportOptions rep;
    rep.plots = !vm.count("no-plots");
    rep.plot_warnings = &warnings;
    const auto files = write_accuracy_report(result, vm["out"].as<std::string>(), rep);
    print_accuracy_summary(result, std::cout);
    return report_written(files, warnings);
  }
  if (kind != "sweep") {
    const DesignStudy study = load_design_study(file, parameters_of);
    DesignRunOptions ro;
    ro.threads = threads;
    if (!vm.count("quiet"))
      ro.progress = [](const std::string& s) { std::cerr << "spinvar: " << s << "\n"; };
    ro.stop = &g_stop;
    DesignStudyResult result;
    try {
      const StopSignals signals;
      result = run_design_study(*model, study, ro);
    } catch (const std::invalid_argument& e) {
      throw InputError(file, "", e.what());
    } catch (const Interrupted& e) {
      // An optimisation has no state to resume from short of its whole history: it runs again.
      std::cerr << "spinvar: interrupted by " << (g_signal == SIGTERM ? "SIGTERM" : "SIGINT")
                << ": " << e.what() << "; no results written (a design study starts again "
                << "from the beginning when run again)\n";
      return 128 + (g_signal == SIGTERM ? SIGTERM : SIGINT);
    }
    std::vector<std::string> warnings;
    ReportOptions rep;
    rep.plots = !vm.count("no-plots");
    rep.plot_warnings = &warnings;
    const auto files = write_design_report(result, vm["out"].as<std::string>(), rep);
    print_design_summary(result, std::cout);
    return report_written(files, warnings);
  }
  const Study study = load_study(file, parameters_of);
  RunOptions ro;
  ro.threads = threads;
  if (!vm.count("quiet"))
    ro.progress = [](const std::string& s) { std::cerr << "spinvar: " << s << "\n"; };
  if (vm.count("max-memory")) {
    const double mib = vm["max-memory"].as<double>();
    if (!(mib > 0 && mib < 1e12))
      throw InputError("", "--max-memory", "expected a positive number of MiB");
    ro.memory_limit = static_cast<std::size_t>(mib * 1024 * 1024);
  }
  const std::filesystem::path out = vm["out"].as<std::string>();
  Checkpoint checkpoint = Checkpoint::open(checkpoint_path(out, study.name), study, model->plugin(),
                                           vm.count("resume"));
  if (ro.progress && checkpoint.resumed())
    ro.progress("resuming from " + checkpoint.file().string() + " (" +
                std::to_string(checkpoint.finished_count()) + " method runs finished)");
  else if (ro.progress && vm.count("resume"))
    ro.progress("no checkpoint " + checkpoint.file().string() + ": starting from the beginning");
  ro.checkpoint = &checkpoint;
  ro.stop = &g_stop;
  StudyResult result;
  try {
    const StopSignals signals;
    result = run_study(*model, study, ro);
  } catch (const Interrupted& e) {
    std::cerr << "spinvar: interrupted by " << (g_signal == SIGTERM ? "SIGTERM" : "SIGINT") << ": "
              << e.what() << "; no results written; continue with 'spinvar run " << file
              << " --out " << out.string() << " --resume'\n";
    return 128 + (g_signal == SIGTERM ? SIGTERM : SIGINT);
  }
  std::vector<std::string> warnings;
  ReportOptions rep;
  rep.plots = !vm.count("no-plots");
  rep.plot_warnings = &warnings;
  const auto files = write_report(result, out, rep);
  checkpoint.remove();  // the results it led to are written
  print_summary(result, std::cout);
  return report_written(files, warnings);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    std::cerr << kUsage;
    return 2;
  }
  if (args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::cout << kUsage;
    return 0;
  }
  const std::string cmd = args[0];
  args.erase(args.begin());
  try {
    if (cmd == "plugins") return cmd_plugins(args);
    if (cmd == "describe") return cmd_describe(args);
    if (cmd == "modal") return cmd_modal(args);
    if (cmd == "run") return cmd_run(args);
    if (cmd == "check") return cmd_check(args);
    std::cerr << "spinvar: unknown command '" << cmd << "'\n\n" << kUsage;
    return 2;
  } catch (const Usage& e) {
    std::cerr << "spinvar " << cmd << ": " << e.what() << " (see 'spinvar " << cmd << " --help')\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << "spinvar: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "spinvar: error: " << e.what() << "\n";
    return 1;
  }
}
