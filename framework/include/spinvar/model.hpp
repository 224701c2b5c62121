#pragma once
// The plugin interface and the immutable Model built from it.
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "spinvar/autodiff.hpp"
#include "spinvar/mechanism.hpp"
#include "spinvar/parameters.hpp"
#include "spinvar/status.hpp"

namespace spinvar {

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
  virtual std::vector<Parameter> parameters() const = 0;

  // Builds the mechanism for a parameter vector (model parameter order). Must not allocate
  // beyond the capacity `m` already has once it has been built before.
  virtual void build(std::span<const double> p, Mechanism<double>& m) const = 0;
  virtual void build(std::span<const AD1> p, Mechanism<AD1>& m) const = 0;
  virtual void build(std::span<const AD2> p, Mechanism<AD2>& m) const = 0;

  // Output coordinates (names and values from the relative coordinates q).
  virtual std::vector<std::string> output_names() const = 0;
  virtual void outputs(std::span<const double> p, std::span<const double> q,
                       std::span<double> out) const = 0;

  // Where the equilibrium search starts at the lowest speed.
  virtual void initial_coordinates(std::span<const double> p, std::span<double> q) const;

  // For closed loops: coordinate names to take as independent, if the constraint Jacobian
  // allows; empty lets the framework choose by pivoted QR.
  virtual std::vector<std::string> independent_coordinates() const { return {}; }

  virtual bool has_reference() const { return false; }
  virtual ReferencePoint reference(std::span<const double> p, double speed) const;
};

// Implements the three build overloads from one template `Derived::make<S>(p, m)`.
template <class Derived>
class MechanismPlugin : public ModelPlugin {
 public:
  void build(std::span<const double> p, Mechanism<double>& m) const final { call(p, m); }
  void build(std::span<const AD1> p, Mechanism<AD1>& m) const final { call(p, m); }
  void build(std::span<const AD2> p, Mechanism<AD2>& m) const final { call(p, m); }

 private:
  template <class S>
  void call(std::span<const S> p, Mechanism<S>& m) const {
    m.clear();
    static_cast<const Derived*>(this)->template make<S>(p, m);
  }
};

// A model: a plugin, its parameters and the layout of its mechanism. Immutable once built;
// shared by all threads.
class Model {
 public:
  explicit Model(std::shared_ptr<const ModelPlugin> plugin);

  const ModelPlugin& plugin() const { return *plugin_; }
  const std::string& name() const { return name_; }
  const ParameterSet& parameters() const { return params_; }
  const Topology& topology() const { return topology_; }
  std::size_t coordinates() const { return topology_.coordinates(); }
  const std::vector<std::string>& output_names() const { return output_names_; }
  const std::vector<int>& preferred_independent() const { return independent_; }
  std::size_t dof() const { return topology_.dof(); }

  // Throws std::invalid_argument unless p has one finite value per parameter inside its range.
  void check_parameters(std::span<const double> p) const;

 private:
  std::shared_ptr<const ModelPlugin> plugin_;
  std::string name_;
  ParameterSet params_;
  Topology topology_;
  std::vector<std::string> output_names_;
  std::vector<int> independent_;
};

}  // namespace spinvar

// Exports a plugin class from a shared library under the name the registry looks for.
#include <boost/dll/alias.hpp>
#define SPINVAR_EXPORT_PLUGIN(Class)                             \
  namespace spinvar_plugin_export {                              \
  inline std::shared_ptr<spinvar::ModelPlugin> create_plugin() { \
    return std::make_shared<Class>();                            \
  }                                                              \
  }                                                              \
  BOOST_DLL_ALIAS(spinvar_plugin_export::create_plugin, spinvar_create_plugin)
