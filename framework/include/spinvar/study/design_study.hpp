#pragma once
// Robust-design study files ("kind": "optimise" | "allocate"), read and validated in full before
// anything runs (schema: studies/README.md).
#include <boost/json.hpp>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "spinvar/design/optimise.hpp"
#include "spinvar/model/model.hpp"
#include "spinvar/study/study.hpp"

namespace spinvar {

struct MonteCarloCheck {
  bool enabled = false;
  std::size_t samples = 4000;
  std::uint64_t seed = 1;
};

struct DesignStudy {
  std::filesystem::path file;
  std::string name, description, plugin;
  std::filesystem::path model;
  DesignProblem problem;  // modes 0-based
  MonteCarloCheck check;
  boost::json::object source;
  // Where each mode came from, so that check_design_study can name it.
  std::string objective_mode_path;
  std::vector<std::string> constraint_mode_paths;
};

// "sweep" for a study without "kind" (or "kind": "sweep"), else "optimise", "allocate" or
// "accuracy" (accuracy_study.hpp).
// Throws InputError for a file that is not a JSON object or an unknown kind.
std::string study_kind(const std::filesystem::path& file);

// Reads and validates an optimise or allocate study. Throws InputError naming the file, the
// JSON path, what was expected and what came.
DesignStudy load_design_study(const std::filesystem::path& file, const ParametersOf& parameters_of);

// Checks what needs the model itself: every mode exists. Throws InputError.
void check_design_study(const DesignStudy& study, const Model& model);

}  // namespace spinvar
