// gnuplot.hpp: scripts from plots, and PNGs staged beside other files.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "spinvar/io/gnuplot.hpp"
#include "support/scratch.hpp"

namespace {

namespace fs = std::filesystem;
using namespace spinvar;
using spinvar::test::Scratch;

std::set<std::string> listing(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

gnuplot::Plot objective_plot(const fs::path& file) {
  gnuplot::Plot p(file, "objective \"per\" iteration", "objective (-)");
  p.xlabel = "iteration";
  p.log_y = true;
  p.series.push_back({"run 1",
                      "with linespoints lw 2",
                      gnuplot::colour(0),
                      {{1, 3.0}, {2, 1.5}, {3, std::nan("")}, {4, 0.5}}});
  p.series.push_back({"", "with lines", gnuplot::colour(1), {{1, std::nan("")}}});  // no data
  return p;
}

}  // namespace

TEST_CASE("gnuplot: quoting and the script of a plot", "[gnuplot]") {
  CHECK(gnuplot::quote_text("a \"b\" \\ c\nd") == "\"a \\\"b\\\" \\\\ c d\"");
  CHECK(gnuplot::quote_path("/tmp/it's.png") == "'/tmp/it''s.png'");
  CHECK(std::string(gnuplot::colour(0)) == gnuplot::colour(10));

  const gnuplot::Plot p = objective_plot("x.png");
  CHECK(p.has_data());
  CHECK(!p.series[1].has_data());
  std::size_t block = 3;
  const std::string s = gnuplot::plot_script(p, "/tmp/out.png", block);
  CHECK(block == 4);  // one data block: the empty series is left out
  CHECK(s.find("set output '/tmp/out.png'\n") != std::string::npos);
  CHECK(s.find("set xlabel \"iteration\" noenhanced\n") != std::string::npos);
  CHECK(s.find("set logscale y\n") != std::string::npos);
  CHECK(s.find("set logscale x\n") == std::string::npos);
  // A log axis ticks at powers of ten, written 10^k: the terminal's enhanced mode on for them,
  // every text still plain.
  CHECK(s.find("set termoption enhanced\n") != std::string::npos);
  CHECK(s.find("set format y \"10^{%L}\"\n") != std::string::npos);
  CHECK(s.find("set format x") == std::string::npos);
  CHECK(s.find("title \"run 1\" noenhanced") != std::string::npos);
  CHECK(s.find("set rmargin") != std::string::npos);  // the last x label not clipped
  CHECK(s.find("$d3 << EOD\n1 3\n2 1.5\n\n4 0.5\nEOD\n") != std::string::npos);  // NaN: a gap
  CHECK(s.find("title \"run 1\"") != std::string::npos);
  CHECK(s.find("unset output") != std::string::npos);
}

TEST_CASE("gnuplot: point labels, horizontal levels, key entries without data, ranges",
          "[gnuplot]") {
  gnuplot::Plot p("x.png", "t", "y");
  p.x_range = std::pair{1e-5, 10.0};
  gnuplot::Series named{"", "with labels", gnuplot::colour(2), {{1, 2}, {3, std::nan("")}, {4, 5}}};
  named.labels = {"samples=100", "never drawn", "level=2"};
  p.series.push_back(named);
  gnuplot::Series none{"start 4: ROUNDOFF_LIMITED", "with lines lw 2", gnuplot::colour(3), {}};
  none.key_without_data = true;
  p.series.push_back(none);
  p.levels.push_back({0.01, "target 1 %", "dt 3", "#000000"});
  std::size_t block = 0;
  const std::string s = gnuplot::plot_script(p, "/tmp/out.png", block);
  CHECK(block == 1);
  CHECK(s.find("$d0 << EOD\n1 2 \"samples=100\"\n\n4 5 \"level=2\"\nEOD\n") != std::string::npos);
  CHECK(s.find("$d0 using 1:2:3 with labels noenhanced tc rgb") != std::string::npos);
  CHECK(s.find("keyentry with lines lw 2 lc rgb \"" + std::string(gnuplot::colour(3)) +
               "\" title \"start 4: ROUNDOFF_LIMITED\" noenhanced") != std::string::npos);
  CHECK(s.find("0.01 with lines dt 3 lc rgb \"#000000\" title \"target 1 %\" noenhanced") !=
        std::string::npos);
  CHECK(s.find("set xrange [1e-05:10]\n") != std::string::npos);
  CHECK(s.find("set termoption noenhanced\n") != std::string::npos);  // no log axis
  // gnuplot draws it.
  Scratch dir;
  Staging staging;
  gnuplot::Plot q = p;
  q.file = dir.dir() / "q.png";
  gnuplot::stage_plots(staging, {q});
  staging.commit();
  CHECK(fs::exists(dir.dir() / "q.png"));
}

TEST_CASE("gnuplot: PNGs are staged and appear with the other files", "[gnuplot]") {
  Scratch s;
  Staging staging;
  staging.stage_text(s.dir() / "r.json", "{}\n");
  gnuplot::stage_plots(staging, {objective_plot(s.dir() / "r_a.png")});
  gnuplot::stage_pngs(staging, {s.dir() / "r_b.png"}, [](const std::vector<fs::path>& tmp) {
    return "set output " + gnuplot::quote_path(tmp.at(0)) + "\nplot sin(x)\nunset output\n";
  });
  CHECK(staging.size() == 3);
  staging.commit();
  CHECK(listing(s.dir()) == std::set<std::string>{"r.json", "r_a.png", "r_b.png"});
  std::ifstream in(s.dir() / "r_b.png", std::ios::binary);
  std::string magic(8, '\0');
  in.read(magic.data(), 8);
  CHECK(magic == std::string("\x89PNG\r\n\x1a\n", 8));
}

TEST_CASE("gnuplot: failures throw and the staging leaves nothing", "[gnuplot]") {
  Scratch s;
  {
    Staging staging;
    staging.stage_text(s.dir() / "r.json", "{}\n");
    CHECK_THROWS_WITH(gnuplot::stage_plots(staging, {objective_plot(s.dir() / "a.png")},
                                           "spinvar-no-such-gnuplot"),
                      Catch::Contains("gnuplot"));
    CHECK_THROWS_WITH(gnuplot::stage_pngs(staging, {s.dir() / "b.png"},
                                          [](const std::vector<fs::path>&) {
                                            return std::string("plot sin(x)\n");
                                          }),
                      Catch::Contains("did not write") && Catch::Contains("b.png"));
    CHECK_THROWS_WITH(gnuplot::run("gnuplot", "this is not gnuplot\n"),
                      Catch::Contains("gnuplot ('gnuplot') failed"));
  }
  CHECK(listing(s.dir()).empty());
  Staging empty;
  gnuplot::stage_plots(empty, {}, "spinvar-no-such-gnuplot");  // nothing to draw: not run
  CHECK(empty.size() == 0);
}

TEST_CASE("gnuplot: error bars as a third column", "[gnuplot]") {
  gnuplot::Plot p("x.png", "t", "y");
  gnuplot::Series s{"mc", "with yerrorbars pt 7", gnuplot::colour(0),
                    {{1, 2}, {2, std::nan("")}, {3, 4}}};
  s.errors = {0.5, 0.25, std::nan("")};  // a point without a bar draws it with none
  p.series.push_back(s);
  std::size_t block = 0;
  const std::string text = gnuplot::plot_script(p, "/tmp/out.png", block);
  CHECK(text.find("$d0 << EOD\n1 2 0.5\n\n3 4 0\nEOD\n") != std::string::npos);
  CHECK(text.find("$d0 using 1:2:3 with yerrorbars pt 7 lc rgb") != std::string::npos);
}
