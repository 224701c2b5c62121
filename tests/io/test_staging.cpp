// Staging: several files appear together on commit, or none of them; nothing is left behind.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "spinvar/io/staging.hpp"
#include "support/scratch.hpp"

namespace {

namespace fs = std::filesystem;
using spinvar::Staging;
using spinvar::test::Scratch;

std::set<std::string> listing(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("staging: files appear only on commit, all together", "[staging]") {
  Scratch s;
  Staging staging;
  staging.stage_text(s.dir() / "a.json", "{}\n");
  staging.stage_text(s.dir() / "b.csv", "x\n1\n");
  CHECK(staging.size() == 2);
  // Only hidden temporaries so far.
  for (const auto& name : listing(s.dir())) CHECK(name.rfind(".", 0) == 0);
  CHECK(listing(s.dir()).size() == 2);
  const auto files = staging.commit();
  CHECK(files == std::vector<fs::path>{s.dir() / "a.json", s.dir() / "b.csv"});
  CHECK(listing(s.dir()) == std::set<std::string>{"a.json", "b.csv"});
  CHECK(slurp(s.dir() / "b.csv") == "x\n1\n");
  CHECK(staging.size() == 0);
  CHECK(staging.commit().empty());  // nothing left to commit
}

TEST_CASE("staging: without a commit nothing remains", "[staging]") {
  Scratch s;
  s.write("a.json", "old");
  {
    Staging staging;
    staging.stage_text(s.dir() / "a.json", "new");
    const fs::path tmp = staging.reserve(s.dir() / "c.png");
    CHECK(fs::exists(tmp));
    CHECK(tmp.parent_path() == s.dir());
  }
  CHECK(listing(s.dir()) == std::set<std::string>{"a.json"});
  CHECK(slurp(s.dir() / "a.json") == "old");
}

TEST_CASE("staging: a failed rename rolls the commit back", "[staging]") {
  Scratch s;
  fs::create_directory(s.dir() / "b.csv");  // a directory in the way of the second file
  s.write("b.csv/inside", "x");
  Staging staging;
  staging.stage_text(s.dir() / "a.json", "{}");
  staging.stage_text(s.dir() / "b.csv", "1");
  staging.stage_text(s.dir() / "c.txt", "2");
  CHECK_THROWS_WITH(staging.commit(), Catch::Contains("cannot write") &&
                                          Catch::Contains((s.dir() / "b.csv").string()));
  // a.json was renamed first and removed again; the temporaries go with the staging.
  CHECK(!fs::exists(s.dir() / "a.json"));
  CHECK(!fs::exists(s.dir() / "c.txt"));
  CHECK(staging.size() == 2);
}

TEST_CASE("staging: seal checks what another program wrote", "[staging]") {
  Scratch s;
  Staging staging;
  const fs::path tmp = staging.reserve(s.dir() / "p.png");
  CHECK_THROWS_WITH(staging.seal(tmp, "\x89PNG", "the painter"),
                    Catch::Contains("the painter did not write") &&
                        Catch::Contains((s.dir() / "p.png").string()));
  std::ofstream(tmp, std::ios::binary) << "\x89PNG and the rest";
  staging.seal(tmp, "\x89PNG", "the painter");
  CHECK_THROWS_AS(staging.seal(s.dir() / "other", "x", "w"), std::logic_error);
  staging.commit();
  CHECK(listing(s.dir()) == std::set<std::string>{"p.png"});
}

TEST_CASE("staging: a missing directory is named in the error", "[staging]") {
  Scratch s;
  Staging staging;
  const fs::path p = s.dir() / "no" / "x.txt";
  CHECK_THROWS_WITH(staging.stage_text(p, "x"), Catch::Contains(p.string()));
  CHECK_THROWS_WITH(staging.reserve(p), Catch::Contains(p.string()));
  CHECK(staging.size() == 0);
}
