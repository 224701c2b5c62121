// write_report: the study's files, staged and committed together.
#include "spinvar/report/report.hpp"

#include <algorithm>
#include <stdexcept>
#include <system_error>

#include "report/report_detail.hpp"
#include "spinvar/common/contract.hpp"
#include "spinvar/io/gnuplot.hpp"
#include "spinvar/io/staging.hpp"
#include "spinvar/report/report_contributions.hpp"

namespace spinvar {
namespace {

namespace fs = std::filesystem;

void check_study_name(const std::string& name) {
  if (name.empty() || name == "." || name == ".." ||
      name.find_first_of(std::string_view("/\0", 2)) != std::string::npos)
    throw std::runtime_error("study name '" + name + "' cannot be used as a file name");
}

}  // namespace

void ReportOptions::validate() const {
  detail::check_option(!plots || !gnuplot.empty(), "ReportOptions", "gnuplot", "''",
                       "must name a program when plots are drawn");
}

void commit_plots(const std::function<void(Staging&)>& stage, const std::vector<fs::path>& finals,
                  const ReportOptions& options, std::vector<fs::path>& written) {
  try {
    Staging plots;
    stage(plots);
    const std::vector<fs::path> done = plots.commit();
    written.insert(written.end(), done.begin(), done.end());
  } catch (const std::runtime_error& e) {
    std::error_code ec;
    for (const fs::path& f : finals) fs::remove(f, ec);  // an older run's, beside new results
    if (!options.plot_warnings) throw;
    options.plot_warnings->push_back(e.what());
  }
}

std::vector<fs::path> write_report(const StudyResult& r, const fs::path& dir,
                                   const ReportOptions& options) {
  options.validate();
  check_study_name(r.study);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create directory " + dir.string() + ": " + ec.message());
  if (!fs::is_directory(dir, ec))
    throw std::runtime_error("cannot create directory " + dir.string() + ": not a directory");

  // Results first, then the plots: all of them appear on commit, or none.
  const detail::Layout l = detail::layout_of(r);
  const auto stats = detail::summarise(r, l);
  // Results first and on their own, then the plots: a plot that fails loses no result.
  const DirectoryLock lock(dir);
  Staging staging;
  staging.stage_text(dir / (r.study + ".csv"), detail::moments_csv(r));
  staging.stage_text(dir / (r.study + "_nominal.csv"), detail::nominal_csv(r));
  staging.stage_text(dir / (r.study + ".json"), detail::report_json(r, l, stats));
  if (!r.contributions.empty())
    staging.stage_text(dir / (r.study + "_contributions.csv"), contributions_csv(r.contributions));
  if (!r.engine_orders.empty())
    staging.stage_text(dir / (r.study + "_critical_speeds.csv"), detail::critical_speeds_csv(r));
  std::vector<fs::path> written = staging.commit();
  if (!options.plots) return written;
  const std::vector<gnuplot::Plot> plots = detail::build_plots(r, l, dir);
  std::vector<fs::path> finals;
  for (const auto& p : plots) finals.push_back(p.file);
  std::vector<int> share_modes;
  for (int mode : r.modes)
    if (std::any_of(r.contributions.begin(), r.contributions.end(),
                    [&](const ContributionRow& c) { return c.mode == mode; })) {
      share_modes.push_back(mode);
      finals.push_back(dir / (r.study + "_contributions_mode" + std::to_string(mode) + ".png"));
    }
  commit_plots(
      [&](Staging& s) {
        gnuplot::stage_plots(s, plots, options.gnuplot);
        for (std::size_t i = 0; i < share_modes.size(); ++i) {
          const fs::path png = finals[plots.size() + i];
          const int mode = share_modes[i];
          gnuplot::stage_pngs(
              s, {png},
              [&](const std::vector<fs::path>& tmp) {
                return shares_script(r.contributions, r.cases, mode, r.study, tmp[0], r.units);
              },
              options.gnuplot);
        }
      },
      finals, options, written);
  return written;
}

}  // namespace spinvar
