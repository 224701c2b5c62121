#pragma once
// Writes a StudyResult out: long-form CSV, nominal CSV, JSON summary, gnuplot PNGs, terminal table.
// The parts other writers can use are public on their own: staging.hpp (atomic files),
// json_writer.hpp, csv.hpp, gnuplot.hpp and text_table.hpp.
#include <filesystem>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "spinvar/results.hpp"
#include "spinvar/staging.hpp"  // write_file_atomically, which used to be declared here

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

}  // namespace spinvar
