#pragma once
// Error-against-time study files ("kind": "accuracy"), read and validated in full before
// anything runs (schema: studies/README.md): a model, one tolerance case, points (speeds), modes,
// and the methods with the settings to measure, each against a converged reference quadrature.
#include <boost/json.hpp>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "spinvar/analysis/quantity.hpp"
#include "spinvar/methods/method.hpp"
#include "spinvar/model/model.hpp"
#include "spinvar/study/study.hpp"

namespace spinvar {

struct AccuracyPoint {
  double speed = 0.0;  // rad/s
  std::string label;   // e.g. "near the critical speed"; may be empty
};

// One measured run: a method with one setting of its options.
struct AccuracySetting {
  MethodSpec spec;
  std::string setting;  // "samples=1000 seed=1", "level=3 grid=smolyak"; "-" without options
};

struct ReferenceOptions {
  double tolerance = 1e-7;           // relative tolerance of the adaptive quadrature's moments
  std::size_t max_intervals = 400;   // per adaptive Gauss-Kronrod integral
  double max_evaluations = 400'000;  // of a reference point over more than two variables
  void validate() const;             // throws std::invalid_argument naming the field and its rule
};

struct AccuracyStudy : StudyHeader {
  ToleranceCase tolerances;                               // "case"
  std::vector<int> modes;                                 // 0-based
  std::vector<Quantity> quantities{Quantity::frequency};  // "quantities", in the file's order
  std::vector<AccuracyPoint> points;                      // in the file's order
  std::vector<AccuracySetting> settings;
  ReferenceOptions reference;
  // A setting is within the target when its mean's and its std's errors are both at most this
  // share of the reference std ("target_error", in (0, 1)).
  double target_error = 0.01;
};

// The settings measured when a study gives no "methods": Monte Carlo at 100, 1000, 10000 and
// 100000 samples, quasi Monte Carlo at 128, 1024, 8192 and 65536, tensor collocation at levels
// 1 to 6, first order, and second order when the method table has it.
std::vector<AccuracySetting> default_accuracy_settings();

// A method's spec from its options object, validated by its own reader (errors name `file` and
// `path`). Throws InputError, also for an unknown method.
MethodSpec method_spec_from_json(std::string_view name, const boost::json::object& options,
                                 const std::string& file = "", const std::string& path = "");

// Reads and validates an accuracy study. Throws InputError naming the file, the JSON path, what
// was expected and what came.
AccuracyStudy load_accuracy_study(const StudyDocument& document, const ParametersOf& parameters_of);
AccuracyStudy load_accuracy_study(const std::filesystem::path& file,
                                  const ParametersOf& parameters_of);

// What needs the model: every mode exists, a method that needs a closed form has one. Throws
// InputError.
void check_accuracy_study(const AccuracyStudy& study, const Model& model);

}  // namespace spinvar
