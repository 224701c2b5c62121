#include "cli/command.hpp"

#include <cmath>
#include <iostream>

#include "spinvar/common/errors.hpp"
#include "spinvar/io/number_text.hpp"
#include "spinvar/kernel/assembly.hpp"
#include "spinvar/study/model_file.hpp"

namespace spinvar::cli {

namespace {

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

}  // namespace

std::optional<po::variables_map> parse_command(const std::vector<std::string>& args,
                                               const po::options_description& opts,
                                               const char* positional,
                                               const std::string& epilogue) {
  po::positional_options_description pos;
  if (positional) pos.add(positional, 1);
  po::variables_map vm = parse(args, opts, pos);
  if (vm.count("help")) {
    std::cout << opts << epilogue;
    return std::nullopt;
  }
  return vm;
}

po::typed_value<double>* number_value(double default_value) {
  return po::value<double>()->default_value(default_value, number_text(default_value));
}

boost::json::value number(double x) {
  // + 0.0: a zero is written 0, not -0.
  return std::isfinite(x) ? boost::json::value(x + 0.0) : boost::json::value(nullptr);
}

double read_speed(const po::variables_map& vm) {
  const double speed = vm["speed"].as<double>();
  if (!std::isfinite(speed) || speed < 0) {
    std::ostringstream got;
    got << speed;
    throw InputError("", "--speed", "expected a finite non-negative speed, got " + got.str());
  }
  return speed;
}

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
    c.model = std::make_unique<Model>(assembled_model(reg.load(plugin), options));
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

std::atomic<bool> g_stop{false};
volatile sig_atomic_t g_signal = 0;

namespace {
extern "C" void on_stop_signal(int sig) {
  g_signal = sig;
  g_stop.store(true);
}
}  // namespace

StopSignals::StopSignals() {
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

StopSignals::~StopSignals() {
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
}

std::function<void(const std::string&)> progress_lines(const po::variables_map& vm) {
  if (vm.count("quiet")) return {};
  return [](const std::string& s) { std::cerr << "spinvar: " << s << "\n"; };
}

int interrupted(const std::string& what, const std::string& advice) {
  std::cerr << "spinvar: interrupted by " << (g_signal == SIGTERM ? "SIGTERM" : "SIGINT") << ": "
            << what << "; " << advice << "\n";
  return 128 + (g_signal == SIGTERM ? SIGTERM : SIGINT);
}

int report_written(const std::vector<std::filesystem::path>& files,
                   const std::vector<std::string>& warnings) {
  std::cout << "\nwrote:";
  for (const auto& f : files) std::cout << " " << f.string();
  std::cout << "\n";
  for (const auto& w : warnings)
    std::cerr << "spinvar: warning: results written, but the plots were not drawn: " << w << "\n";
  return warnings.empty() ? 0 : 4;
}

}  // namespace spinvar::cli
