#pragma once
// The plugin interface and the immutable Model built from it.
//
// A plugin describes its model once, in a build phase (ModelPlugin::build): it declares its
// parameters (units, ranges, defaults) and receives a symbolic Value for each, reads its integer
// options, names its outputs, and writes its mechanism in Values. The framework records that
// description on a tape and replays it for every scalar its derivative engine uses, so nothing
// in this interface depends on those scalars. Everything else a plugin provides (outputs,
// starting point, closed form) works on plain doubles, with parameters read by name.
#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "spinvar/common/status.hpp"
#include "spinvar/model/mechanism.hpp"
#include "spinvar/model/parameters.hpp"
#include "spinvar/model/symbolic.hpp"

namespace spinvar {

// Bumped whenever ModelPlugin, ModelBuilder, Mechanism or Value change layout or meaning; a
// plugin built against another version is refused at load time.
inline constexpr int kPluginApiVersion = 2;

// Parameter values of a model, read by name (and its option values).
class ParameterValues {
 public:
  ParameterValues(const ParameterSet& set, std::span<const double> values,
                  const OptionValues& options);
  // Throws std::invalid_argument naming the parameter if it is not declared.
  double operator[](std::string_view name) const { return values_[set_->index(name)]; }
  std::size_t index(std::string_view name) const { return set_->index(name); }
  int option(std::string_view name) const;
  const ParameterSet& set() const { return *set_; }
  std::span<const double> values() const { return values_; }

 private:
  const ParameterSet* set_;
  std::span<const double> values_;
  const OptionValues* options_;
};

// What a plugin writes its model into during ModelPlugin::build.
class ModelBuilder {
 public:
  ModelBuilder(const std::vector<OptionSpec>& specs, const OptionValues& options);

  // The value of a declared option (its nominal unless the model file sets it).
  int option(std::string_view name) const;
  // Declares a parameter and returns the symbol to build the mechanism with. Throws
  // std::invalid_argument on a duplicate name, an empty unit or a nominal outside its range.
  Value parameter(const Parameter& declaration);
  // The symbol of a parameter declared before; throws std::invalid_argument if there is none.
  Value parameter(std::string_view name) const;
  // Output coordinates, in order, each with its unit ("rad", "m"; empty: none or unknown);
  // without any, the outputs are the coordinates themselves.
  void output(std::string name, std::string unit = "") {
    outputs_.push_back(std::move(name));
    output_units_.push_back(std::move(unit));
  }
  // For closed loops: a coordinate (its body's name) to take as independent.
  void independent_coordinate(std::string name) { independent_.push_back(std::move(name)); }
  Mechanism<Value>& mechanism() { return mechanism_; }

  // Read by the framework.
  const std::vector<Parameter>& parameters() const { return parameters_; }
  const std::vector<std::string>& outputs() const { return outputs_; }
  const std::vector<std::string>& output_units() const { return output_units_; }
  const std::vector<std::string>& independent() const { return independent_; }
  const OptionValues& options() const { return options_; }

 private:
  OptionValues options_;
  std::vector<Parameter> parameters_;
  std::vector<int> nodes_;  // the tape node of each parameter
  std::vector<std::string> outputs_, output_units_, independent_;
  Mechanism<Value> mechanism_;
};

// A closed-form reference for one speed (the "analytic" method), derived by the plugin author
// independently of the multibody formulation.
struct ReferenceMode {
  Status status = Status::ok;
  double frequency = 0.0;  // damped natural frequency, rad/s
  double damping_ratio = 0.0;
  std::vector<double> dfrequency;  // d frequency / d parameter, one per model parameter
};

struct ReferencePoint {
  Status status = Status::ok;
  std::vector<double> outputs;       // the plugin's output coordinates at the equilibrium
  std::vector<ReferenceMode> modes;  // ascending frequency at rest, tracked as the plugin sees fit
};

class ModelPlugin {
 public:
  virtual ~ModelPlugin() = default;
  virtual std::string name() const = 0;
  virtual std::string description() const = 0;
  virtual std::vector<OptionSpec> options() const { return {}; }

  // The build phase: parameters, outputs and the mechanism (see ModelBuilder). Called once per
  // Model; the mechanism's structure must not depend on parameter values.
  virtual void build(ModelBuilder& b) const = 0;

  // Output coordinates from the relative coordinates q (default: q itself).
  virtual void outputs(const ParameterValues& p, std::span<const double> q,
                       std::span<double> out) const;
  // Where the equilibrium search starts at the lowest speed (default: all zero).
  virtual void initial_coordinates(const ParameterValues& p, std::span<double> q) const;

  virtual bool has_reference() const { return false; }
  virtual ReferencePoint reference(const ParameterValues& p, double speed) const;
};

// A model: a plugin with its options, its parameters and the layout of its mechanism.
// Immutable once built; shared by all threads.
class Model {
 public:
  // Runs the plugin's build phase and checks the mechanism (analyse_topology, spring lengths
  // and closed loops at the starting point). Throws std::invalid_argument naming the plugin and
  // what is wrong, InputError for bad options.
  explicit Model(std::shared_ptr<const ModelPlugin> plugin, const OptionValues& options = {});

  const ModelPlugin& plugin() const { return *plugin_; }
  const std::string& name() const { return name_; }
  const OptionValues& options() const { return options_; }
  const ParameterSet& parameters() const { return params_; }
  const Topology& topology() const { return topology_; }
  std::size_t coordinates() const { return topology_.coordinates(); }
  const std::vector<std::string>& output_names() const { return output_names_; }
  // Per coordinate its unit from its joint ("rad" revolute, "m" prismatic); per output the
  // plugin's (the coordinates' where the outputs are the coordinates).
  const std::vector<std::string>& coordinate_units() const { return coordinate_units_; }
  const std::vector<std::string>& output_units() const { return output_units_; }
  const std::vector<int>& preferred_independent() const { return independent_; }
  std::size_t dof() const { return topology_.dof(); }

  // Unique among the models of a process (never reused), for workspace caches.
  std::uint64_t id() const { return id_; }
  // The recorded description, replayed by the framework for each scalar (instantiate.hpp).
  const Tape& tape() const { return tape_; }
  const Mechanism<Value>& mechanism_template() const { return mechanism_; }

  // The plugin's double-valued functions, with the parameters by name.
  ParameterValues values(std::span<const double> p) const { return {params_, p, options_}; }
  void outputs(std::span<const double> p, std::span<const double> q, std::span<double> out) const;
  void initial_coordinates(std::span<const double> p, std::span<double> q) const;
  ReferencePoint reference(std::span<const double> p, double speed) const;

  // Throws std::invalid_argument unless p has one finite value per parameter inside its range.
  void check_parameters(std::span<const double> p) const;

 private:
  std::shared_ptr<const ModelPlugin> plugin_;
  std::uint64_t id_ = 0;
  std::string name_;
  OptionValues options_;
  ParameterSet params_;
  Tape tape_;
  Mechanism<Value> mechanism_;
  Topology topology_;
  std::vector<std::string> output_names_, coordinate_units_, output_units_;
  std::vector<int> independent_;
};

// Builds the double mechanism of a model at parameter values p.
void build_mechanism(const Model& model, std::span<const double> p, Mechanism<double>& m);

}  // namespace spinvar
