#pragma once
// What the spinvar command's subcommands share: their option parsing, the model a command works
// on, the stop signals of a run and the end of every run (internal to the command).
#include <signal.h>

#include <atomic>
#include <boost/json.hpp>
#include <boost/program_options.hpp>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "spinvar/model/model.hpp"
#include "spinvar/model/plugin.hpp"
#include "spinvar/report/report.hpp"

namespace spinvar::cli {

namespace po = boost::program_options;

// A command line the command cannot parse: exit status 2 with the command's name.
struct Usage : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A command's arguments, with one positional argument named `positional` (none if null); with
// --help, the options printed, then `epilogue`, and nothing returned (the command then exits 0).
std::optional<po::variables_map> parse_command(const std::vector<std::string>& args,
                                               const po::options_description& opts,
                                               const char* positional,
                                               const std::string& epilogue = {});

// A double option with a default, printed in --help as written ("1e-06", not the 17 digits
// program_options gives a double).
po::typed_value<double>* number_value(double default_value);

// A JSON number, or null for a value that is not finite.
boost::json::value number(double x);

// --speed, checked: finite and non-negative.
double read_speed(const po::variables_map& vm);

// NAME=VALUE of --set or --option.
std::pair<std::string, double> name_value(const std::string& kv, const std::string& flag);

// --model, --option and --set.
void add_model_options(po::options_description& opts);

// The model a command works on: the plugin with the model file's and --option's options, and
// the parameter values from the plugin's nominals, the model file and --set.
struct Chosen {
  std::unique_ptr<Model> model;
  std::vector<double> values;
};
Chosen choose_model(const PluginRegistry& reg, const std::string& plugin,
                    const po::variables_map& vm);

// SIGINT and SIGTERM during a run: the first sets g_stop, which the run checks (a sweep stops
// within a sample and keeps its checkpoint); the handler is then reset, so a second one kills.
extern std::atomic<bool> g_stop;
extern volatile sig_atomic_t g_signal;
struct StopSignals {
  struct sigaction old_int {
  }, old_term{};
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
};

// Progress lines on stderr, or none with --quiet.
std::function<void(const std::string&)> progress_lines(const po::variables_map& vm);

// An interrupted run: says so with `advice`, and returns the exit status 128 + the signal.
int interrupted(const std::string& what, const std::string& advice);

// The files written, and the plots that could not be drawn: exit status 4 then (the results
// are all there, some plots are not).
int report_written(const std::vector<std::filesystem::path>& files,
                   const std::vector<std::string>& warnings);

// The end of every run: `write` writes the results with the report options of the command line
// (plots unless --no-plots) and returns the files, `summarise` prints the summary, and the files
// are listed.
template <class Write, class Summarise>
int finish_run(const po::variables_map& vm, const Write& write, const Summarise& summarise) {
  std::vector<std::string> warnings;
  ReportOptions rep;
  rep.plots = !vm.count("no-plots");
  rep.plot_warnings = &warnings;
  const std::vector<std::filesystem::path> files = write(rep);
  summarise();
  return report_written(files, warnings);
}

// The subcommands, each in a source of its own: the arguments after the command's name.
int plugins(const std::vector<std::string>& args);
int describe(const std::vector<std::string>& args);
int modal(const std::vector<std::string>& args);
int check(const std::vector<std::string>& args);
int run(const std::vector<std::string>& args);

}  // namespace spinvar::cli
