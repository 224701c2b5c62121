#pragma once
// A study file, read and validated in full before anything runs (schema: studies/README.md).
#include <boost/json.hpp>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "spinvar/methods/method.hpp"
#include "spinvar/methods/results.hpp"
#include "spinvar/model/parameters.hpp"
#include "spinvar/model/uncertainty.hpp"
#include "spinvar/study/model_file.hpp"

namespace spinvar {

struct Study {
  std::filesystem::path file;      // the study file as given
  std::string name;                // "study"
  std::string description;         // optional "description"
  std::string plugin;              // "plugin"
  std::filesystem::path model;     // "model" resolved against the study's folder; empty if absent
  OptionValues options;            // the model file's "options" (structural, fix the parameters)
  std::vector<double> parameters;  // plugin nominal, then the model file, then "set"
  std::vector<double> speeds;      // rad/s, non-negative, strictly increasing
  std::vector<int> modes;          // 1-based mode numbers
  std::vector<ToleranceCase> cases;
  std::vector<MethodSpec> methods;   // "methods", each read by its entry of methods()
  std::optional<PaperTiming> paper;  // optional "paper": the reference timings to compare with
  boost::json::object source;        // the study as read
};

// Reads and validates a study. Throws InputError naming the file, the JSON path and the
// problem (unknown key, missing field, wrong type, bad value, unknown plugin or parameter).
Study load_study(const std::filesystem::path& file, const ParametersOf& parameters_of);

}  // namespace spinvar
