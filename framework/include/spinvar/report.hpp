#pragma once
// Writes a StudyResult out: long-form CSV, nominal CSV, JSON summary, gnuplot PNGs, terminal table.
#include <filesystem>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "spinvar/results.hpp"

namespace spinvar {

struct ReportOptions {
  bool plots = true;
  std::string gnuplot = "gnuplot";  // program name (searched on PATH) or path; no arguments
};

// Writes DIR/<study>.csv, DIR/<study>_nominal.csv, DIR/<study>.json and the PNG plots. Every file
// is written to a temporary name in DIR and renamed into place only when all of them are
// complete, so a failure leaves nothing partial behind (and no temporaries). Creates DIR if
// needed. Throws std::runtime_error naming the file on I/O failure, and mentioning gnuplot if
// gnuplot is missing or fails. Returns the files written, in the order above.
std::vector<std::filesystem::path> write_report(const StudyResult& r,
                                                const std::filesystem::path& dir,
                                                const ReportOptions& options = {});

// The terminal summary table: per case, method and mode the largest and mean standard deviation,
// then the timing table with the ratios to first order (and the paper's when the study gives its
// "paper" timings).
void print_summary(const StudyResult& r, std::ostream& os);

// Writes to a temporary file beside `path`, fsyncs and closes it, then renames it over `path`.
// The parent directory must exist. Throws std::runtime_error naming `path`; on failure the old
// file (if any) is untouched and no temporary remains.
void write_file_atomically(const std::filesystem::path& path, std::string_view contents);

}  // namespace spinvar
