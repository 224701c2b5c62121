#pragma once
// What a moment method's run function reads (method.hpp): the model, the study's nominal
// design, speeds and modes, and the nominal path (evaluator.hpp) computed once for all methods
// and cases.
#include <atomic>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "spinvar/analysis/evaluator.hpp"
#include "spinvar/analysis/quantity.hpp"
#include "spinvar/methods/method.hpp"
#include "spinvar/model/model.hpp"
#include "spinvar/uncertainty/monte_carlo.hpp"

namespace spinvar {

// How the sweep stops and resumes a sampling method's run (the other methods are quick: they
// are checkpointed once finished): a stop flag checked before every sample, the state of an
// interrupted run to continue from, and a callback after each folded block (to checkpoint it).
struct SamplingCheckpoint {
  const std::atomic<bool>* stop = nullptr;
  std::optional<SampleReduction> resume;
  std::function<void(const SampleReduction&)> folded;
};

// What a method's run function gets: the model, the study's nominal values, speeds and modes,
// and the nominal path computed for the needs of the study's methods (its sensitivities' columns
// the variables toleranced in any case, sorted; its references the plugin's closed form).
struct MethodContext {
  const Model& model;
  std::span<const double> parameters;  // the nominal design (model parameter order)
  std::span<const double> speeds;      // rad/s, increasing
  std::span<const int> modes;          // 0-based indices into the tracked modes
  const NominalPath& nominal;
  const EquilibriumOptions& equilibrium;
  std::function<void(const std::string&)> progress;           // a progress line; may be empty
  SamplingCheckpoint* sampling = nullptr;                     // may be null: run to the end
  std::span<const Quantity> quantities = default_quantities;  // what each row propagates

  void say(const std::string& line) const {
    if (progress) progress(line);
  }
};

}  // namespace spinvar
