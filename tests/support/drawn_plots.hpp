#pragma once
// What the report asked gnuplot to draw: a study's report written with gnuplot behind a wrapper
// that keeps every script it is given, read back as plots of titled series with their data.
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "spinvar/report/report.hpp"
#include "support/scratch.hpp"

namespace spinvar::test {

struct DrawnSeries {
  std::string title, clause;              // the key's title; the whole plot clause
  std::vector<std::vector<double>> rows;  // the data lines' numbers (gaps left out)
};

struct DrawnPlot {
  std::string title;   // the plot's title
  std::string output;  // the (staged) file it was drawn into
  std::string script;  // from `set output` to `unset output`
  std::vector<DrawnSeries> series;
};

// Writes `r`'s report into dir/out through the wrapper and returns every plot drawn.
inline std::vector<DrawnPlot> drawn_plots(const StudyResult& r, const Scratch& dir) {
  const std::filesystem::path log = dir.dir() / "scripts.gp";
  const std::filesystem::path wrapper =
      dir.write("gnuplot.sh", "#!/bin/sh\ntee -a '" + log.string() + "' | gnuplot \"$@\"\n");
  std::filesystem::permissions(wrapper, std::filesystem::perms::owner_all);
  ReportOptions options;
  options.gnuplot = wrapper.string();
  write_report(r, dir.dir() / "out", options);
  std::ifstream in(log);
  std::stringstream all;
  all << in.rdbuf();
  const std::string text = all.str();
  std::vector<DrawnPlot> plots;
  static const std::regex plot_re("set output '([^']*)'\\n([\\s\\S]*?)unset output");
  static const std::regex title_re("set title \"([^\"]*)\"");
  static const std::regex block_re("(\\$d\\d+) << EOD\\n([^E]*)EOD");
  static const std::regex clause_re("(\\$d\\d+) using [^\\n]*?(title \"([^\"]*)\"|notitle)");
  for (auto p = std::sregex_iterator(text.begin(), text.end(), plot_re);
       p != std::sregex_iterator(); ++p) {
    DrawnPlot d;
    d.output = (*p)[1];
    d.script = (*p)[2];
    std::smatch t;
    if (std::regex_search(d.script, t, title_re)) d.title = t[1];
    std::map<std::string, std::vector<std::vector<double>>> blocks;
    for (auto b = std::sregex_iterator(d.script.begin(), d.script.end(), block_re);
         b != std::sregex_iterator(); ++b) {
      std::istringstream lines((*b)[2].str());
      auto& rows = blocks[(*b)[1]];
      for (std::string line; std::getline(lines, line);) {
        if (line.empty()) continue;
        std::istringstream cells(line);
        std::vector<double> v;
        for (double x; cells >> x;) v.push_back(x);
        rows.push_back(v);
      }
    }
    for (auto c = std::sregex_iterator(d.script.begin(), d.script.end(), clause_re);
         c != std::sregex_iterator(); ++c)
      d.series.push_back({(*c)[3], (*c)[0], blocks[(*c)[1]]});
    plots.push_back(std::move(d));
  }
  return plots;
}

}  // namespace spinvar::test

namespace spinvar::test {

// The plot whose title contains `part`, or null.
inline const DrawnPlot* find_plot(const std::vector<DrawnPlot>& plots, const std::string& part) {
  for (const DrawnPlot& p : plots)
    if (p.title.find(part) != std::string::npos) return &p;
  return nullptr;
}

// The series of `p` titled `title`, or null.
inline const DrawnSeries* find_series(const DrawnPlot& p, const std::string& title) {
  for (const DrawnSeries& s : p.series)
    if (s.title == title) return &s;
  return nullptr;
}

}  // namespace spinvar::test
