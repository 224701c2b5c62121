// write_report: the study's files, staged and committed together.
#include "spinvar/report.hpp"

#include <algorithm>
#include <stdexcept>
#include <system_error>

#include "report_detail.hpp"
#include "spinvar/gnuplot.hpp"
#include "spinvar/report_contributions.hpp"
#include "spinvar/staging.hpp"

namespace spinvar {
namespace {

namespace fs = std::filesystem;

void check_study_name(const std::string& name) {
  if (name.empty() || name == "." || name == ".." ||
      name.find_first_of(std::string_view("/\0", 2)) != std::string::npos)
    throw std::runtime_error("study name '" + name + "' cannot be used as a file name");
}

}  // namespace

std::vector<fs::path> write_report(const StudyResult& r, const fs::path& dir,
                                   const ReportOptions& options) {
  check_study_name(r.study);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create directory " + dir.string() + ": " + ec.message());
  if (!fs::is_directory(dir, ec))
    throw std::runtime_error("cannot create directory " + dir.string() + ": not a directory");

  // Results first, then the plots: all of them appear on commit, or none.
  const detail::Layout l = detail::layout_of(r);
  const auto stats = detail::summarise(r, l);
  Staging staging;
  staging.stage_text(dir / (r.study + ".csv"), detail::moments_csv(r));
  staging.stage_text(dir / (r.study + "_nominal.csv"), detail::nominal_csv(r));
  staging.stage_text(dir / (r.study + ".json"), detail::report_json(r, l, stats));
  if (!r.contributions.empty())
    staging.stage_text(dir / (r.study + "_contributions.csv"), contributions_csv(r.contributions));
  if (options.plots) {
    gnuplot::stage_plots(staging, detail::build_plots(r, l, dir), options.gnuplot);
    for (int mode : r.modes) {
      const bool any = std::any_of(r.contributions.begin(), r.contributions.end(),
                                   [&](const ContributionRow& c) { return c.mode == mode; });
      if (!any) continue;
      const fs::path png = dir / (r.study + "_contributions_mode" + std::to_string(mode) + ".png");
      gnuplot::stage_pngs(
          staging, {png},
          [&](const std::vector<fs::path>& tmp) {
            return shares_script(r.contributions, r.cases, mode, r.study, tmp[0]);
          },
          options.gnuplot);
    }
  }
  return staging.commit();
}

}  // namespace spinvar
