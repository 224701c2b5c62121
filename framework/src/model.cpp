#include "spinvar/model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace spinvar {

void ModelPlugin::initial_coordinates(std::span<const double>, std::span<double> q) const {
  for (double& x : q) x = 0.0;
}

ReferencePoint ModelPlugin::reference(std::span<const double>, double) const {
  throw std::logic_error("plugin '" + name() + "' has no closed-form reference");
}

Model::Model(std::shared_ptr<const ModelPlugin> plugin) : plugin_(std::move(plugin)) {
  if (!plugin_) throw std::invalid_argument("null plugin");
  name_ = plugin_->name();
  try {
    params_ = ParameterSet(plugin_->parameters());
    Mechanism<double> m;
    const std::vector<double> p = params_.nominal();
    plugin_->build(p, m);
    topology_ = analyse_topology(m);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("plugin '" + name_ + "': " + e.what());
  }
  output_names_ = plugin_->output_names();
  for (const std::string& name : plugin_->independent_coordinates()) {
    const auto& names = topology_.coordinate_names;
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end())
      throw std::invalid_argument("plugin '" + name_ + "': independent coordinate '" + name +
                                  "' is not a coordinate of its mechanism");
    independent_.push_back(static_cast<int>(it - names.begin()));
  }
  if (!independent_.empty() && independent_.size() != topology_.dof())
    throw std::invalid_argument(
        "plugin '" + name_ + "' names " + std::to_string(independent_.size()) +
        " independent coordinates for " + std::to_string(topology_.dof()) + " degrees of freedom");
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

}  // namespace spinvar
