#pragma once
// Writes an accuracy study out: DIR/<study>.csv (one row per point, mode and method setting),
// DIR/<study>.json (how each reference was made and how accurate it is, and per point and mode
// the recommendation: the cheapest setting within the study's target error, and per method its
// cheapest setting within the target or why it has none), then a log-log PNG per point and mode
// of the error against wall time, per method, its points labelled with their settings and the
// target drawn (DIR/<study>_point<k>_mode<m>.png), and the terminal table.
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

// Per point and mode: the reference and its accuracy, the recommended method and setting (the
// cheapest within the target error) and, per other method, why it is not the one.
void print_accuracy_summary(const AccuracyResult& r, std::ostream& os);

}  // namespace spinvar
