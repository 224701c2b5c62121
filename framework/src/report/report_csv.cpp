// The study's CSV files: the moments in long form and the nominal path.
#include <cmath>
#include <limits>

#include "report/report_detail.hpp"
#include "spinvar/io/csv.hpp"
#include "spinvar/io/number_text.hpp"

namespace spinvar::detail {

namespace {

// std over |mean|: the spread as a share of the value; NaN where the mean is 0 or missing.
double relative_std(const MomentRow& row) {
  return std::isfinite(row.mean) && row.mean != 0.0 && std::isfinite(row.std)
             ? row.std / std::abs(row.mean)
             : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

std::string moments_csv(const StudyResult& r) {
  std::string out =
      "case,speed,mode,quantity,method,mean,std,mean_se,std_se,damping_ratio,evaluations,seconds,"
      "status,"
      "overdamped_fraction,failed_fraction,tracking_failed_fraction,nonlinearity,bifurcation_"
      "margin,damping_margin,"
      "residual,stiffness_condition,relative_std\n";
  // NaN in the columns after status: not applicable to the row's method, an empty field.
  auto optional = [](double x) { return std::isnan(x) ? std::string() : number_text(x); };
  for (const auto& row : r.rows) {
    out += csv_field(row.case_name) + ',' + number_text(row.speed) + ',' +
           std::to_string(row.mode) + ',' + std::string(to_string(row.quantity)) + ',' +
           csv_field(row.method) + ',' + number_text(row.mean) + ',' + number_text(row.std) + ',' +
           number_text(row.mean_se) + ',' + number_text(row.std_se) + ',' +
           number_text(row.damping_ratio) + ',' + std::to_string(row.evaluations) + ',' +
           number_text(row.seconds) + ',' + std::string(to_string(row.status)) + ',' +
           optional(row.overdamped_fraction) + ',' + optional(row.failed_fraction) + ',' +
           optional(row.tracking_failed_fraction) + ',' + optional(row.nonlinearity) + ',' +
           optional(row.bifurcation_margin) + ',' + optional(row.damping_margin) + ',' +
           optional(row.residual) + ',' + optional(row.stiffness_condition) + ',' +
           optional(relative_std(row)) + '\n';
  }
  return out;
}

std::string nominal_csv(const StudyResult& r) {
  std::string out = "speed,status,stable";
  for (const auto& name : r.output_names) out += ',' + csv_field(name);
  for (const char* prefix : {"frequency_", "damping_ratio_", "mode_status_"})
    for (int m : r.modes) out += ',' + csv_field(prefix + std::to_string(m));
  out += '\n';
  // A row shorter than the header (e.g. no equilibrium, so no outputs) gets empty fields.
  auto values = [&](const std::vector<double>& v, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) out += ',' + (i < v.size() ? number_text(v[i]) : "");
  };
  for (const auto& row : r.nominal) {
    out += number_text(row.speed) + ',' + std::string(to_string(row.status)) + ',' +
           (row.stable ? "true" : "false");
    values(row.outputs, r.output_names.size());
    values(row.frequencies, r.modes.size());
    values(row.damping_ratios, r.modes.size());
    for (std::size_t i = 0; i < r.modes.size(); ++i)
      out += ',' + (i < row.mode_status.size() ? std::string(to_string(row.mode_status[i])) : "");
    out += '\n';
  }
  return out;
}

std::string critical_speeds_csv(const StudyResult& r) {
  std::string out = "case,mode,order,speed,std,status\n";
  for (const CriticalSpeedRow& c : r.critical_speeds)
    out += csv_field(c.case_name) + ',' + std::to_string(c.mode) + ',' + number_text(c.order) +
           ',' + number_text(c.speed) + ',' + number_text(c.std) + ',' +
           std::string(to_string(c.status)) + '\n';
  return out;
}

}  // namespace spinvar::detail
