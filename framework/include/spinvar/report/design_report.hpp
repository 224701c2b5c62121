#pragma once
// Writes a robust-design study out: JSON summary, convergence history, variance contributions,
// PNG plots (std against speed before and after with the band shaded and the flagged stretch
// dashed, history, contribution shares), and the terminal's before/after table.
#include <filesystem>
#include <ostream>
#include <vector>

#include "spinvar/report/report.hpp"
#include "spinvar/run/design_run.hpp"

namespace spinvar {

// Writes DIR/<study>.json, DIR/<study>_history.csv, DIR/<study>_contributions.csv,
// DIR/<study>_profile.csv and the PNGs, all or nothing (as write_report). Returns the files.
std::vector<std::filesystem::path> write_design_report(const DesignStudyResult& r,
                                                       const std::filesystem::path& dir,
                                                       const ReportOptions& options = {});

// The JSON summary (what DIR/<study>.json holds).
boost::json::object design_summary_json(const DesignStudyResult& r);

// Before/after table of the variables, the objective and the constraints with their units (a
// variable at a bound of its box marked), every start's outcome, the Monte Carlo check per
// speed (the farthest when there are many) and its verdict.
void print_design_summary(const DesignStudyResult& r, std::ostream& os);

}  // namespace spinvar
