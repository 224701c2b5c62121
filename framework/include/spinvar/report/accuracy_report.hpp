#pragma once
// Writes an accuracy study out: DIR/<study>_accuracy.csv (one row per point, mode and method
// setting), DIR/<study>_accuracy.json (how each reference was made and how accurate it is, and
// per point the cheapest setting of each method within 1 % of the reference standard
// deviation), then a log-log PNG per point of the error against wall time, per method
// (DIR/<study>_accuracy_<point>.png), and the terminal table.
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "spinvar/report/report.hpp"
#include "spinvar/run/accuracy_run.hpp"

namespace spinvar {

// The CSV's header: point,speed,mode,method,setting,mean_error,std_error,seconds,evaluations.
std::string accuracy_csv(const AccuracyResult& r);

boost::json::object accuracy_summary_json(const AccuracyResult& r);

// Results (CSV, JSON) committed first under a DirectoryLock, then the plots (commit_plots).
// Returns the files written.
std::vector<std::filesystem::path> write_accuracy_report(const AccuracyResult& r,
                                                         const std::filesystem::path& dir,
                                                         const ReportOptions& options = {});

// Per point and mode: the reference and its accuracy, then each method's cheapest setting
// within 1 % of the reference std and its time.
void print_accuracy_summary(const AccuracyResult& r, std::ostream& os);

}  // namespace spinvar
