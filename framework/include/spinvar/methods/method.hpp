#pragma once
// Moment methods behind one interface. Each method is one entry of a table, defined in its own
// source file (framework/src/methods/method_<name>.cpp); the study reader, the sweep and the report
// all read the same table, so a new method is one new file and one line in method.cpp.
//
// Adding a method "foo":
//   1. framework/src/methods/method_foo.cpp (including spinvar/methods/method_context.hpp) defines
//   `constinit const Method foo_method{...}` with its
//      name, label, plot style, what it needs from the nominal path, an options reader (or
//      nullptr when it takes none) and its run function;
//   2. method.cpp gets the line `extern const Method foo_method;` and `&foo_method` in the list.
// The study's `methods` then accepts "foo" (and {"foo": {...options}}), the sweep runs it once
// per tolerance case and the report plots and tabulates its rows under its label.
#include <any>
#include <boost/json.hpp>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "spinvar/methods/results.hpp"
#include "spinvar/model/uncertainty.hpp"

namespace spinvar {

namespace detail {
class Reader;  // io/json_reader.hpp (internal): typed JSON access whose errors name file and path
}
struct MethodContext;  // method_context.hpp: what a run function reads

// The steps of the nominal path a method reads. The sweep computes each step once for the
// whole study when any method asks for it, and charges its time to every method that needs it.
struct MethodNeeds {
  bool nominal_path = false;   // equilibria, linearisations and modes along the speeds
  bool sensitivities = false;  // NominalPath::sensitivities (implies nominal_path)
  bool closed_form = false;    // NominalPath::references: the plugin's closed form
};

// One case's result of a method: rows speed-major, then mode, then quantity (speeds.size() *
// modes.size() * quantities.size(), one quantity for a frequency_only method), with every field
// but `seconds` set (the sweep times the run and spreads the time over the rows).
// A part of a run timed on its own (first order's validity indicator): the sweep reports it as
// its own timing line, `<method>_<name>`, and leaves it out of the method's line.
struct MethodPart {
  std::string name;      // "validity"
  double seconds = 0.0;  // wall time inside the run
};

struct MethodOutput {
  std::vector<MomentRow> rows;
  long evaluations = 0;  // model evaluations of its own, beyond the shared nominal-path steps
  std::vector<ContributionRow> contributions;  // first order: each variable's share per row
  // The run was stopped (MethodContext::sampling->stop) before it finished: rows are empty and
  // the state to resume from went to MethodContext::sampling->folded.
  bool interrupted = false;
  std::vector<MethodPart> parts;
};

// Options of the sampling methods: {"samples": n, "seed": s}.
struct SamplingOptions {
  std::size_t samples = 3000;  // 2 to max_samples
  std::uint64_t seed = 1;
  void validate() const;  // throws std::invalid_argument naming the field and its rule
};

// The most samples a study may ask of a sampling method (memory does not grow with it; time does).
inline constexpr std::int64_t max_samples = 100'000'000;

struct Method {
  std::string_view name;        // in study files and the CSV's `method` column: "monte_carlo"
  std::string_view label;       // in plot keys and titles: "Monte Carlo"
  std::string_view plot_style;  // gnuplot "with ..." clause for its curves
  MethodNeeds needs;
  // Reads and validates the method's options object at `path` ({} when the study gives the
  // bare name) into the method's own options type; errors through r name file and path. nullptr:
  // the method takes no options and any key is an error.
  std::any (*read_options)(const detail::Reader& r, const boost::json::object& options,
                           const std::string& path) = nullptr;
  // Runs the method for one tolerance case. `options` is what read_options returned (empty
  // when it is nullptr). Numerical trouble is a row status, never an exception.
  MethodOutput (*run)(const MethodContext& context, const ToleranceCase& c,
                      const std::any& options) = nullptr;
  // Bytes a run holds at most beyond its rows, for `points` (speeds x modes) values per sample
  // on `threads` threads (the memory check before a study runs; `points` counts each quantity);
  // nullptr: nothing to speak of.
  std::size_t (*memory)(const std::any& options, std::size_t points, std::size_t threads) = nullptr;
  // It gives rows for the damped frequency alone, whatever other quantities the study asks for
  // (the plugins' closed forms have no other).
  bool frequency_only = false;
};

// Every method, in the order they are listed in messages and help.
const std::vector<const Method*>& methods();

// Their names, in that order.
std::vector<std::string> method_names();

// The method called `name`, or nullptr.
const Method* find_method(std::string_view name);

// "unknown method 'x' (expected one of: first_order, analytic, monte_carlo) (did you mean ...?)"
std::string unknown_method_message(std::string_view name);

// The label of a method name for plots and tables; an unknown name is its own label.
std::string method_label(std::string_view name);

// The method the others are timed against and plotted beside.
inline constexpr std::string_view baseline_method = "first_order";

// One entry of a study's `methods`: the method and its validated options.
struct MethodSpec {
  const Method* method = nullptr;
  std::any options;  // the method's options type (SamplingOptions for monte_carlo); empty if none

  std::string_view name() const { return method ? method->name : std::string_view("unknown"); }
  template <class T>
  const T& options_as() const {
    return std::any_cast<const T&>(options);
  }
};

// A spec for the method `name` with `options`, or its defaults (what the study reader makes of
// the bare name) when `options` is empty. Throws std::invalid_argument for an unknown name.
MethodSpec method_spec(std::string_view name, std::any options = {});

}  // namespace spinvar
