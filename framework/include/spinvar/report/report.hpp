#pragma once
// Writes a StudyResult out: long-form CSV, nominal CSV, JSON summary, gnuplot PNGs, terminal table.
// The parts other writers can use are public on their own: staging.hpp (atomic files),
// json_writer.hpp, csv.hpp, gnuplot.hpp and text_table.hpp.
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "spinvar/io/staging.hpp"  // write_file_atomically, which used to be declared here
#include "spinvar/methods/results.hpp"

namespace spinvar {

struct ReportOptions {
  bool plots = true;
  std::string gnuplot = "gnuplot";  // program name (searched on PATH) or path; no arguments
  // Where plot failures go. The results (CSV, JSON) are committed before any plot is drawn;
  // when the plots then fail, their older files are removed (they belong to another run) and
  // the reason is appended here, or thrown when this is null.
  std::vector<std::string>* plot_warnings = nullptr;
  void validate() const;  // throws std::invalid_argument naming the field and its rule
};

// Commits the staged plots of a report whose results are already written: on failure removes the
// plots' older files and records the reason in options.plot_warnings (or rethrows). `stage`
// stages the plots into the Staging it is given; `finals` are their final names.
class Staging;
void commit_plots(const std::function<void(Staging&)>& stage,
                  const std::vector<std::filesystem::path>& finals, const ReportOptions& options,
                  std::vector<std::filesystem::path>& written);

// Writes DIR/<study>.csv, DIR/<study>_nominal.csv, DIR/<study>.json (and _contributions.csv),
// then the PNG plots. The results are staged and committed together, then the plots together
// (see commit_plots), all under a DirectoryLock on DIR: a failure leaves no partial file and no
// temporary, and a plot failure loses no result. Creates DIR if needed. Throws
// std::runtime_error naming the file on I/O failure, and mentioning gnuplot if gnuplot is missing
// or fails (unless options.plot_warnings takes it). Returns the files written, in that order.
std::vector<std::filesystem::path> write_report(const StudyResult& r,
                                                const std::filesystem::path& dir,
                                                const ReportOptions& options = {});

// The terminal summary table: per case, method and mode the largest and mean standard deviation,
// then the timing table with the ratios to first order (and the paper's when the study gives its
// "paper" timings).
void print_summary(const StudyResult& r, std::ostream& os);

}  // namespace spinvar
