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
#include "spinvar/analysis/quantity.hpp"
#include "spinvar/common/errors.hpp"
#include "spinvar/model/parameters.hpp"
#include "spinvar/model/uncertainty.hpp"
#include "spinvar/study/model_file.hpp"
#include "spinvar/study/study_header.hpp"

namespace spinvar::detail {

std::vector<double> read_speeds(const Reader& r, const json::value& v, const std::string& path);
// The "modes" array (1-based in the file), as 0-based indices.
std::vector<int> read_modes(const Reader& r, const json::value& v);
// The "quantities" array: a non-empty list of quantity names, each at most once.
std::vector<Quantity> read_quantities(const Reader& r, const json::value& v);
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

// Reads the fields every study kind shares (study, description, plugin, model, set) from
// h.source into h, and returns the plugin's parameters.
ParameterSet read_header(const Reader& r, StudyHeader& h, const ParametersOf& parameters_of);

}  // namespace spinvar::detail
