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

#include "spinvar/analysis/quantity.hpp"
#include "spinvar/methods/method.hpp"
#include "spinvar/methods/results.hpp"
#include "spinvar/model/parameters.hpp"
#include "spinvar/model/uncertainty.hpp"
#include "spinvar/study/model_file.hpp"
#include "spinvar/study/study_header.hpp"

namespace spinvar {

// A sweep study. Modes are 0-based here and everywhere after the reader; 1-based only in files
// and in what is written.
struct Study : StudyHeader {
  std::vector<double> speeds;  // rad/s, non-negative, strictly increasing
  std::vector<int> modes;      // 0-based mode indices
  std::vector<Quantity> quantities{Quantity::frequency};  // "quantities", in the file's order
  std::vector<ToleranceCase> cases;
  std::vector<MethodSpec> methods;   // "methods", each read by its entry of methods()
  std::optional<PaperTiming> paper;  // optional "paper": the reference timings to compare with
  // Optional "units": what the plots and the terminal show speeds and frequencies in.
  FrequencyUnit units = FrequencyUnit::rad_per_s;
  // Optional "engine_orders": the Campbell diagram's lines omega = k Omega, whose crossings
  // with the modes are the critical speeds; empty: none.
  std::vector<double> engine_orders{1.0, 2.0};
};

// Reads and validates a study. Throws InputError naming the file, the JSON path and the
// problem (unknown key, missing field, wrong type, bad value, unknown plugin or parameter).
Study load_study(const StudyDocument& document, const ParametersOf& parameters_of);
Study load_study(const std::filesystem::path& file, const ParametersOf& parameters_of);

}  // namespace spinvar
