#pragma once
// A model's mechanism assembled at its starting point: the check that a loaded model can be
// analysed at all, run once when it is loaded (assembled_model) and by `spinvar check`.
#include <Eigen/Dense>
#include <memory>
#include <span>

#include "spinvar/model/model.hpp"

namespace spinvar {

// The mechanism at parameters p assembled from the plugin's initial coordinates: closed loops
// closed by Gauss-Newton, every point-to-point spring of non-zero length. Returns the assembled
// coordinates; throws std::invalid_argument naming the cut joint or force element otherwise.
Eigen::VectorXd check_assembly(const Model& model, std::span<const double> p);

// The model of a plugin with the given options, checked to assemble at its nominal parameters:
// what every command and study loads. Throws std::invalid_argument starting "plugin '<name>': ".
Model assembled_model(std::shared_ptr<const ModelPlugin> plugin, const OptionValues& options = {});

}  // namespace spinvar
