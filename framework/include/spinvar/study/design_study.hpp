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

// The header's parameters are also the problem's start design.
struct DesignStudy : StudyHeader {
  DesignProblem problem;  // modes 0-based
  MonteCarloCheck check;
  // Where each mode came from, so that check_design_study can name it.
  std::string objective_mode_path;
  std::vector<std::string> constraint_mode_paths;
};

// Reads and validates an optimise or allocate study. Throws InputError naming the file, the
// JSON path, what was expected and what came.
DesignStudy load_design_study(const StudyDocument& document, const ParametersOf& parameters_of);
DesignStudy load_design_study(const std::filesystem::path& file, const ParametersOf& parameters_of);

// Checks what needs the model itself: every mode exists. Throws InputError.
void check_design_study(const DesignStudy& study, const Model& model);

}  // namespace spinvar
