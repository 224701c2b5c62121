// Damaged checkpoints: a real one (interrupted inside a Monte Carlo run, so it holds finished runs
// and folded blocks of samples) truncated at every block boundary and inside every block, with
// flipped bytes, and one of another study, are refused naming the file; the one safe recovery
// (only the final newline lost) resumes to the numbers of an uninterrupted run. Through the
// program: a refusal leaves the checkpoint and the earlier results as they were, and a run
// without --resume gives the uninterrupted run's results.
#include <atomic>
#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "spinvar/common/errors.hpp"
#include "spinvar/run/checkpoint.hpp"
#include "spinvar/run/sweep.hpp"
#include "spinvar/study/study.hpp"
#include "support/cli.hpp"
#include "support/support.hpp"

namespace {

using spinvar::Checkpoint;
using spinvar::InputError;
using spinvar::test::pendulum_model;

// First order and 640 Monte Carlo samples (10 blocks of 64) on the double pendulum, small
// enough that each block of its checkpoint can be damaged in turn (an open hashes the library
// and the plugin, a few milliseconds).
json::object checkpoint_study(const std::string& description) {
  return json::parse(R"({
    "study": "ck", "description": ")" +
                     description + R"(",
    "plugin": "double_pendulum", "model": ")" +
                     kModelFile.string() + R"(",
    "speeds": {"from": 0, "to": 4, "count": 3}, "modes": [1, 2],
    "cases": [
      {"name": "lengths", "tolerances": {"L1": {"relative": 0.03}, "L2": {"absolute": 0.02}}}],
    "methods": ["first_order", {"monte_carlo": {"samples": 640, "seed": 7}}]})")
      .as_object();
}

spinvar::Study load(const fs::path& file) {
  return spinvar::load_study(file,
                             [](const std::string&) { return pendulum_model().parameters(); });
}

// The study run in this process through `ck` (null: none), optionally interrupted at the first
// progress line of its Monte Carlo (a block or a few folded by then).
spinvar::StudyResult run(const spinvar::Study& study, Checkpoint* ck, bool interrupt_in_sampling) {
  std::atomic<bool> interrupt{false};
  spinvar::RunOptions ro;
  ro.threads = 2;
  ro.checkpoint = ck;
  ro.stop = &interrupt;
  ro.progress = [&](const std::string& line) {
    if (interrupt_in_sampling && line.find("monte carlo, case lengths:") != std::string::npos &&
        line.find("samples") != std::string::npos)
      interrupt = true;
  };
  return spinvar::run_study(pendulum_model(), study, ro);
}

// Every number of the rows and contributions, bit for bit (the time columns aside).
void check_same_numbers(const spinvar::StudyResult& a, const spinvar::StudyResult& b) {
  REQUIRE(a.rows.size() == b.rows.size());
  for (std::size_t i = 0; i < a.rows.size(); ++i) {
    const auto &x = a.rows[i], &y = b.rows[i];
    INFO("row " << i << ": " << x.case_name << " " << x.method << " " << x.speed);
    CHECK(x.case_name == y.case_name);
    CHECK(x.method == y.method);
    CHECK(x.quantity == y.quantity);
    CHECK(std::bit_cast<std::uint64_t>(x.mean) == std::bit_cast<std::uint64_t>(y.mean));
    CHECK(std::bit_cast<std::uint64_t>(x.std) == std::bit_cast<std::uint64_t>(y.std));
    CHECK(std::bit_cast<std::uint64_t>(x.std_se) == std::bit_cast<std::uint64_t>(y.std_se));
    CHECK(x.evaluations == y.evaluations);
    CHECK(x.status == y.status);
  }
  REQUIRE(a.contributions.size() == b.contributions.size());
  for (std::size_t i = 0; i < a.contributions.size(); ++i)
    CHECK(std::bit_cast<std::uint64_t>(a.contributions[i].share) ==
          std::bit_cast<std::uint64_t>(b.contributions[i].share));
}

// Where the writer's blocks end: each ',', ']' or '}' (outside strings) that separates or
// closes a top-level field, a finished run or one of its fields, a field of the partial run,
// or one folded moments entry (nesting depth 3 at most; the rows' cells are inside blocks).
std::vector<std::size_t> block_ends(const std::string& text) {
  std::vector<std::size_t> ends;
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    if (c == '{' || c == '[') ++depth;
    if ((c == ',' || c == '}' || c == ']') && depth <= 3) ends.push_back(i);
    if (c == '}' || c == ']') --depth;
  }
  return ends;
}

// Opens the checkpoint text `text` (written to `file`) for `study`: "" if it was accepted,
// else the InputError's message (which must name the file).
std::string open_refused(const spinvar::Study& study, const fs::path& file,
                         const std::string& text) {
  std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
  try {
    const Checkpoint ck = Checkpoint::open(file, study, pendulum_model().plugin(), true);
    if (!ck.resumed()) return "not resumed";
    return "";
  } catch (const InputError& e) {
    CHECK(e.file() == file.string());
    return e.what();
  }
}

}  // namespace

TEST_CASE("checkpoint: a study of several quantities resumes to the uninterrupted numbers",
          "[checkpoint][quantities]") {
  const Scratch s;
  json::object o = checkpoint_study("q");
  o["quantities"] = json::array{"damping_ratio", "frequency", "natural_frequency"};
  const spinvar::Study study = load(s.write("ck.json", json::serialize(o)));
  const fs::path file = spinvar::checkpoint_path(s.dir() / "out", study.name);
  const spinvar::StudyResult whole = run(study, nullptr, false);
  REQUIRE(whole.rows.size() == 2 * 3 * 2 * 3);  // methods x speeds x modes x quantities
  {
    Checkpoint ck = Checkpoint::open(file, study, pendulum_model().plugin(), false);
    REQUIRE_THROWS_AS(run(study, &ck, true), spinvar::Interrupted);
  }
  // Each quantity its own folded moments.
  const json::object kept = json::parse(read_file(file)).as_object();
  REQUIRE(kept.at("partial").at("pooled").as_array().size() == 3 * 2 * 3);
  Checkpoint resumed = Checkpoint::open(file, study, pendulum_model().plugin(), true);
  REQUIRE(resumed.resumed());
  REQUIRE(resumed.partial(0, 1) != nullptr);
  check_same_numbers(run(study, &resumed, false), whole);
}

TEST_CASE("checkpoint: truncated, flipped or another study's is refused naming the file",
          "[checkpoint]") {
  const Scratch s;
  const fs::path study_file = s.write("ck.json", json::serialize(checkpoint_study("a")));
  const spinvar::Study study = load(study_file);
  const fs::path file = spinvar::checkpoint_path(s.dir() / "out", study.name);
  const spinvar::StudyResult whole = run(study, nullptr, false);

  Checkpoint ck = Checkpoint::open(file, study, pendulum_model().plugin(), false);
  REQUIRE_THROWS_AS(run(study, &ck, true), spinvar::Interrupted);
  const std::string kept = read_file(file);
  REQUIRE(!kept.empty());
  REQUIRE(kept.back() == '\n');
  {
    // What the test relies on: finished runs and a partial one with folded blocks.
    const json::object o = json::parse(kept).as_object();
    REQUIRE(o.at("finished").as_array().size() == 1);
    REQUIRE(o.at("partial").is_object());
    REQUIRE(o.at("partial").at("pooled").as_array().size() == 6);
  }

  // The intact checkpoint, and the only damage that loses nothing (the final newline), resume
  // to the uninterrupted run's numbers.
  for (const std::string& text : {kept, kept.substr(0, kept.size() - 1)}) {
    REQUIRE(open_refused(study, file, text).empty());
    Checkpoint resumed = Checkpoint::open(file, study, pendulum_model().plugin(), true);
    REQUIRE(resumed.resumed());
    CHECK(resumed.finished_count() == 1);
    REQUIRE(resumed.partial(0, 1) != nullptr);
    CHECK(resumed.partial(0, 1)->state.blocks > 0);
    CHECK(resumed.partial(0, 1)->state.blocks < 10);
    check_same_numbers(run(study, &resumed, false), whole);
  }

  {
    // Truncated at every block boundary and inside every block.
    const std::vector<std::size_t> ends = block_ends(kept);
    REQUIRE(ends.size() > 20);
    std::vector<std::size_t> cuts{0}, middles;
    std::size_t start = 0;
    for (std::size_t e : ends) {
      cuts.push_back(e + 1);  // the block before the boundary whole, nothing after
      middles.push_back((start + e) / 2);
      start = e + 1;
    }
    cuts.insert(cuts.end(), middles.begin(), middles.end());
    for (std::size_t cut : cuts) {
      if (cut >= kept.size() - 1) continue;  // (the newline's loss is safe, above)
      INFO("truncated to " << cut << " of " << kept.size() << " bytes");
      const std::string why = open_refused(study, file, kept.substr(0, cut));
      CHECK_THAT(why, Catch::Contains(file.string()) && Catch::Contains("not a checkpoint") &&
                          Catch::Contains("without --resume"));
    }

    // A flipped bit inside every block, and where one still parses: a hex digit of a row's
    // speed and of a folded mean, a letter of the case's and the method's names, a digit of
    // the evaluations and of the blocks folded, the status.
    std::vector<std::size_t> flips = middles;
    const auto at = [&](const std::string& what, std::size_t offset) {
      const std::size_t i = kept.find(what);
      REQUIRE(i != std::string::npos);
      return i + what.size() + offset;
    };
    for (std::size_t i :
         {at("\"rows\":[[\"", 12), at("\"rows\":[[\"", 1), at("\"rows\":[[\"lengths\",\"", 22),
          at("\"evaluations\":", 0), at(",\"o", 0), at("\"pooled\":[\"", 32),
          at("\"blocks\":\"", 15), at("\"checksum\":\"", 3)})
      flips.push_back(i);
    for (std::size_t i : flips) {
      std::string text = kept;
      text[i] = static_cast<char>(text[i] ^ 0x01);
      INFO("byte " << i << " '" << kept[i] << "' flipped, in ..."
                   << kept.substr(i > 20 ? i - 20 : 0, 40) << "...");
      const std::string why = open_refused(study, file, text);
      CHECK_FALSE(why.empty());
      CHECK_THAT(why, Catch::Contains(file.string()));
    }
  }

  {
    // Another study's checkpoint at the same path.
    const fs::path other_file = s.write("other.json", json::serialize(checkpoint_study("b")));
    const spinvar::Study other = load(other_file);
    REQUIRE(other.name == study.name);  // the same checkpoint path
    std::ofstream(file, std::ios::binary | std::ios::trunc) << kept;
    try {
      Checkpoint::open(file, other, pendulum_model().plugin(), true);
      FAIL("another study's checkpoint was accepted");
    } catch (const InputError& e) {
      CHECK(e.json_path() == "study_hash");
      CHECK_THAT(e.what(), Catch::Contains(file.string()) &&
                               Catch::Contains("another study file") &&
                               Catch::Contains("without --resume"));
    }
  }
}

TEST_CASE("checkpoint: the program refuses a damaged one and loses nothing", "[checkpoint]") {
  const Scratch s;
  const fs::path study_file = s.write("ck.json", json::serialize(checkpoint_study("a")));
  const spinvar::Study study = load(study_file);
  const fs::path out = s.dir() / "out", whole = s.dir() / "whole";
  const fs::path file = spinvar::checkpoint_path(out, study.name);
  // A checkpoint of this build (the program and this test share the library and the plugin).
  {
    Checkpoint ck = Checkpoint::open(file, study, pendulum_model().plugin(), false);
    REQUIRE_THROWS_AS(run(study, &ck, true), spinvar::Interrupted);
  }
  const std::string kept = read_file(file);
  const Run w =
      run_spinvar({"run", study_file.string(), "--out", whole.string(), "--no-plots", "-q"});
  REQUIRE(w.status == 0);
  // Earlier results in the output folder, beside the damaged checkpoint.
  for (const char* f : {"ck.csv", "ck_nominal.csv", "ck.json", "ck_contributions.csv"})
    fs::copy_file(whole / f, out / f);
  const std::set<std::string> before = listing(out);

  std::string flipped = kept;
  const std::size_t digit = kept.find("\"rows\":[[\"lengths\",\"") + 20;
  flipped[digit] = static_cast<char>(flipped[digit] ^ 0x01);  // a speed's hex digit
  const fs::path other_file = s.write("other.json", json::serialize(checkpoint_study("b")));
  struct Damage {
    const char* what;
    std::string text;
    fs::path study;
  };
  for (const Damage& d :
       {Damage{"truncated", kept.substr(0, kept.size() / 2), study_file},
        Damage{"flipped", flipped, study_file}, Damage{"another study", kept, other_file}}) {
    INFO(d.what);
    s.write("out/.ck.checkpoint", d.text);
    const Run r = run_spinvar(
        {"run", d.study.string(), "--out", out.string(), "--no-plots", "-q", "--resume"});
    INFO("stderr: " << r.err);
    CHECK(r.status == 2);
    CHECK_THAT(r.err, Catch::Contains(file.string()) && Catch::Contains("--resume"));
    CHECK(read_file(file) == d.text);  // the checkpoint kept as it was
    CHECK(listing(out) == before);
    for (const char* f : {"ck.csv", "ck_nominal.csv", "ck.json", "ck_contributions.csv"})
      CHECK(read_file(out / f) == read_file(whole / f));
  }
  // Run again without the checkpoint: the uninterrupted run's results, no checkpoint left.
  const Run again =
      run_spinvar({"run", study_file.string(), "--out", out.string(), "--no-plots", "-q"});
  INFO("stderr: " << again.err);
  REQUIRE(again.status == 0);
  CHECK_FALSE(fs::exists(file));
  CHECK(read_file(out / "ck_nominal.csv") == read_file(whole / "ck_nominal.csv"));
  CHECK(read_file(out / "ck_contributions.csv") == read_file(whole / "ck_contributions.csv"));
  const auto no_seconds = [](std::vector<std::vector<std::string>> csv) {
    std::size_t col = 0;
    while (col < csv[0].size() && csv[0][col] != "seconds") ++col;
    for (auto& row : csv)
      if (col < row.size()) row.erase(row.begin() + static_cast<std::ptrdiff_t>(col));
    return csv;
  };
  CHECK(no_seconds(read_csv(out / "ck.csv")) == no_seconds(read_csv(whole / "ck.csv")));
}
