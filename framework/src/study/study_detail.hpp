#pragma once
// The study reader's pieces, shared by the readers of every study kind (internal to the library).
#include <boost/json.hpp>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include "io/json_reader.hpp"
#include "spinvar/common/errors.hpp"
#include "spinvar/model/parameters.hpp"
#include "spinvar/model/uncertainty.hpp"
#include "spinvar/study/model_file.hpp"

namespace spinvar::detail {

std::vector<double> read_speeds(const Reader& r, const json::value& v, const std::string& path);
std::vector<int> read_modes(const Reader& r, const json::value& v);
Tolerance read_tolerance(const Reader& r, const json::value& v, const std::string& path,
                         std::size_t index, const Parameter& param, double value);
std::vector<Correlation> read_correlations(const Reader& r, const json::value& v,
                                           const std::string& path, const ToleranceCase& c,
                                           const ParameterSet& params);
// One case object at `path`; `earlier` are the cases read before it (names must differ).
ToleranceCase read_case(const Reader& r, const json::value& v, const std::string& path,
                        const ParameterSet& params, const std::vector<double>& values,
                        const std::vector<ToleranceCase>& earlier);
bool valid_study_name(const std::string& s);

// The fields every study kind shares: study, description, plugin, model, set.
struct StudyHeader {
  std::string name, description, plugin;
  std::filesystem::path model;
  OptionValues options;
  ParameterSet params;
  std::vector<double> values;
};
StudyHeader read_header(const Reader& r, const json::object& doc, const std::filesystem::path& file,
                        const ParametersOf& parameters_of);

}  // namespace spinvar::detail
