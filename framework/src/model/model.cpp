#include "spinvar/model/model.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>

#include "model/instantiate.hpp"

namespace spinvar {
namespace {

std::string known_options(const std::vector<OptionSpec>& specs) {
  std::string s;
  for (const auto& o : specs) s += (s.empty() ? "" : ", ") + o.name;
  return s.empty() ? "none" : s;
}

// Options given must be declared and inside their ranges; the rest take their nominal values.
OptionValues resolve_options(const std::string& plugin, const std::vector<OptionSpec>& specs,
                             const OptionValues& given) {
  for (const auto& [name, value] : given) {
    const auto it = std::find_if(specs.begin(), specs.end(),
                                 [&](const OptionSpec& o) { return o.name == name; });
    if (it == specs.end())
      throw std::invalid_argument("plugin '" + plugin + "' has no option '" + name +
                                  "' (options: " + known_options(specs) + ")");
    if (value < it->lower || value > it->upper)
      throw std::invalid_argument("option '" + name + "' = " + std::to_string(value) +
                                  " must be an integer within [" + std::to_string(it->lower) +
                                  ", " + std::to_string(it->upper) + "]");
  }
  OptionValues out;
  for (const auto& o : specs) {
    if (o.nominal < o.lower || o.nominal > o.upper)
      throw std::invalid_argument("plugin '" + plugin + "': option '" + o.name +
                                  "' has its nominal outside its range");
    const auto it = given.find(o.name);
    out[o.name] = it == given.end() ? o.nominal : it->second;
  }
  return out;
}

double lift_double(double x) { return x; }

}  // namespace

ParameterValues::ParameterValues(const ParameterSet& set, std::span<const double> values,
                                 const OptionValues& options)
    : set_(&set), values_(values), options_(&options) {}

int ParameterValues::option(std::string_view name) const {
  const auto it = options_->find(name);
  if (it == options_->end()) throw std::invalid_argument("no option '" + std::string(name) + "'");
  return it->second;
}

ModelBuilder::ModelBuilder(const std::vector<OptionSpec>&, const OptionValues& options)
    : options_(options) {}

int ModelBuilder::option(std::string_view name) const {
  const auto it = options_.find(name);
  if (it == options_.end())
    throw std::invalid_argument("option '" + std::string(name) +
                                "' is read but not declared by ModelPlugin::options()");
  return it->second;
}

Value ModelBuilder::parameter(const Parameter& d) {
  for (const Parameter& p : parameters_)
    if (p.name == d.name)
      throw std::invalid_argument("parameter '" + d.name + "' is declared twice");
  parameters_.push_back(d);
  (void)ParameterSet(parameters_);  // name, nominal and range checked now, where it is declared
  TapeNode n;
  n.op = Op::parameter;
  n.a = static_cast<int>(parameters_.size()) - 1;
  nodes_.push_back(recording_tape().push(n));
  return Value::node(nodes_.back());
}

Value ModelBuilder::parameter(std::string_view name) const {
  for (std::size_t i = 0; i < parameters_.size(); ++i)
    if (parameters_[i].name == name) return Value::node(nodes_[i]);
  throw std::invalid_argument("parameter '" + std::string(name) +
                              "' is used before it is declared");
}

void ModelPlugin::outputs(const ParameterValues&, std::span<const double> q,
                          std::span<double> out) const {
  std::copy(q.begin(), q.begin() + static_cast<std::ptrdiff_t>(out.size()), out.begin());
}

void ModelPlugin::initial_coordinates(const ParameterValues&, std::span<double> q) const {
  std::fill(q.begin(), q.end(), 0.0);
}

ReferencePoint ModelPlugin::reference(const ParameterValues&, double) const {
  throw std::logic_error("plugin '" + name() + "' has no closed-form reference");
}

Model::Model(std::shared_ptr<const ModelPlugin> plugin, const OptionValues& options)
    : plugin_(std::move(plugin)) {
  static std::atomic<std::uint64_t> next{1};
  id_ = next++;
  if (!plugin_) throw std::invalid_argument("null plugin");
  name_ = plugin_->name();
  const std::string who = "plugin '" + name_ + "': ";
  options_ = resolve_options(name_, plugin_->options(), options);
  std::vector<std::string> outputs, output_units, independent;
  try {
    ModelBuilder b(plugin_->options(), options_);
    {
      TapeRecording rec(tape_);
      plugin_->build(b);
    }
    params_ = ParameterSet(b.parameters());
    mechanism_ = b.mechanism();
    outputs = b.outputs();
    output_units = b.output_units();
    independent = b.independent();
  } catch (const std::exception& e) {
    throw std::invalid_argument(who + "build failed: " + e.what());
  }
  const std::vector<double> p = params_.nominal();
  try {
    Mechanism<double> m;
    build_mechanism(*this, p, m);
    topology_ = analyse_topology(m);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(who + e.what());
  }
  for (const int body : topology_.coordinate_body) {
    const JointType j = mechanism_.bodies[static_cast<std::size_t>(body)].joint;
    coordinate_units_.emplace_back(j == JointType::prismatic ? "m" : "rad");
  }
  output_names_ = outputs.empty() ? topology_.coordinate_names : outputs;
  output_units_ = outputs.empty() ? coordinate_units_ : output_units;
  for (const std::string& name : independent) {
    const auto& names = topology_.coordinate_names;
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end())
      throw std::invalid_argument(who + "independent coordinate '" + name +
                                  "' is not a coordinate of its mechanism");
    independent_.push_back(static_cast<int>(it - names.begin()));
  }
  if (!independent_.empty() && independent_.size() != topology_.dof())
    throw std::invalid_argument(who + "names " + std::to_string(independent_.size()) +
                                " independent coordinates for " + std::to_string(topology_.dof()) +
                                " degrees of freedom");
}

void Model::outputs(std::span<const double> p, std::span<const double> q,
                    std::span<double> out) const {
  plugin_->outputs(values(p), q, out);
}

void Model::initial_coordinates(std::span<const double> p, std::span<double> q) const {
  plugin_->initial_coordinates(values(p), q);
}

ReferencePoint Model::reference(std::span<const double> p, double speed) const {
  return plugin_->reference(values(p), speed);
}

void Model::check_parameters(std::span<const double> p) const {
  if (p.size() != params_.size())
    throw std::invalid_argument("model '" + name_ + "' expects " + std::to_string(params_.size()) +
                                " parameters, got " + std::to_string(p.size()));
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Parameter& d = params_[i];
    if (!std::isfinite(p[i]) || p[i] < d.lower || p[i] > d.upper)
      throw std::invalid_argument("parameter '" + d.name + "' = " + std::to_string(p[i]) +
                                  " must be within [" + std::to_string(d.lower) + ", " +
                                  std::to_string(d.upper) + "]");
  }
}

void build_mechanism(const Model& model, std::span<const double> p, Mechanism<double>& m) {
  std::vector<double> nodes;
  detail::instantiate<double>(model.tape(), model.mechanism_template(), p, nodes, lift_double, m);
}

}  // namespace spinvar
