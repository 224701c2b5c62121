#include "spinvar/report/report_contributions.hpp"

#include <algorithm>
#include <cmath>

#include "spinvar/io/csv.hpp"
#include "spinvar/io/gnuplot.hpp"
#include "spinvar/io/number_text.hpp"

namespace spinvar {

std::string contributions_csv(const std::vector<ContributionRow>& rows) {
  std::string out =
      csv_row({"case", "speed", "mode", "parameter", "sensitivity", "std_part", "share"});
  for (const ContributionRow& c : rows)
    out += csv_row({c.case_name, number_text(c.speed), std::to_string(c.mode), c.parameter,
                    number_text(c.sensitivity), number_text(c.std_part), number_text(c.share)});
  return out;
}

std::string shares_script(const std::vector<ContributionRow>& rows,
                          const std::vector<std::string>& cases, int mode, const std::string& title,
                          const std::filesystem::path& out, FrequencyUnit units) {
  std::string s = gnuplot::png_terminal();
  s += "reset\nset output " + gnuplot::quote_path(out) + "\nset multiplot layout " +
       std::to_string(cases.size()) + ",1\n";
  std::size_t block = 0;
  for (const std::string& name : cases) {
    // Parameters in the order they first appear, speeds ascending (a row per speed, grouped by
    // sorting, not by a map keyed on the speed).
    std::vector<std::string> params;
    std::vector<const ContributionRow*> picked;
    for (const ContributionRow& c : rows) {
      if (c.case_name != name || c.mode != mode) continue;
      if (std::find(params.begin(), params.end(), c.parameter) == params.end())
        params.push_back(c.parameter);
      picked.push_back(&c);
    }
    std::stable_sort(
        picked.begin(), picked.end(),
        [](const ContributionRow* a, const ContributionRow* b) { return a->speed < b->speed; });
    const std::string data = "$s" + std::to_string(block++);
    s += data + " << EOD\n";
    for (std::size_t i = 0; i < picked.size();) {
      const double w = picked[i]->speed;
      std::vector<double> shares(params.size(), 0.0);
      for (; i < picked.size() && picked[i]->speed == w; ++i) {
        const auto at = std::find(params.begin(), params.end(), picked[i]->parameter);
        shares[static_cast<std::size_t>(at - params.begin())] = picked[i]->share;  // the last wins
      }
      s += number_text(per_rad_per_s(units) * w);
      double acc = 0.0;
      for (double share : shares) {
        acc += share;
        s += " " + number_text(acc);
      }
      s += "\n";
    }
    s += "EOD\nset title " +
         gnuplot::quote_text(title + ", " + name + ": share of the first-order variance, mode " +
                             std::to_string(mode)) +
         "\nset xlabel " + gnuplot::quote_text("speed (" + std::string(to_string(units)) + ")") +
         "\nset ylabel 'share'\nset yrange [0:1.05]\nset grid\nset key outside right\n";
    if (params.empty()) {
      s += "set label 1 'no first-order variance here' at graph 0.4, graph 0.5\n"
           "plot [0:1] NaN notitle\nunset label 1\n";
      continue;
    }
    s += "plot ";
    for (std::size_t i = 0; i < params.size(); ++i) {
      const std::string lo = i == 0 ? "(0)" : "($" + std::to_string(i + 1) + ")";
      s += std::string(i ? ", " : "") + data + " using 1:" + lo + ":" + std::to_string(i + 2) +
           " with filledcurves fs solid 0.7 lc rgb '" + gnuplot::colour(i) + "' title " +
           gnuplot::quote_text(params[i]);
    }
    s += "\n";
  }
  return s + "unset multiplot\nunset output\n";
}

}  // namespace spinvar
