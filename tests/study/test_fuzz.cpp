// A seeded mutation fuzzer over the shipped study and model files: every mutant is either read
// or refused with an InputError that names the file and where in it, never a crash, a hang, a
// leak or another exception. Run under ASan and UBSan by scripts/test.sh; the count is
// SPINVAR_FUZZ_INPUTS (default 100000 across the corpus).
#include <boost/json.hpp>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "spinvar/common/errors.hpp"
#include "spinvar/model/plugin.hpp"
#include "spinvar/study/accuracy_study.hpp"
#include "spinvar/study/design_study.hpp"
#include "spinvar/study/study.hpp"
#include "support/scratch.hpp"

namespace spinvar::test {
namespace {

namespace fs = std::filesystem;
namespace json = boost::json;

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Values that break readers: wrong types, extremes, empties, near-misses of names.
const std::vector<std::string> kNasty = {"null",
                                         "true",
                                         "-1",
                                         "0",
                                         "1e308",
                                         "-1e308",
                                         "1e-320",
                                         "1e400",
                                         "3.5",
                                         "2.0",
                                         "\"\"",
                                         "\"x\"",
                                         "\"normal\"",
                                         "\"LD_SLSQP\"",
                                         "\"first_order\"",
                                         "[]",
                                         "{}",
                                         "[1, 2]",
                                         "[[]]",
                                         "{\"a\": 1}",
                                         "9007199254740993",
                                         "-0",
                                         "\"\\u0000\"",
                                         "\"\xff\"",
                                         "18446744073709551616"};
const std::vector<std::string> kKeys = {
    "study",      "plugin",       "model",  "set",       "speeds",     "modes",     "cases",
    "methods",    "kind",         "case",   "design",    "allocate",   "objective", "constraints",
    "optimiser",  "check",        "from",   "to",        "count",      "values",    "relative",
    "absolute",   "min",          "max",    "within",    "mode",       "speed",     "quantity",
    "search",     "outside",      "margin", "algorithm", "starts",     "samples",   "seed",
    "tolerances", "correlations", "name",   "paper",     "parameters", "weight",    "minimise"};

// Structural mutations on the parsed document, then serialised.
void mutate_value(json::value& v, std::mt19937_64& rng, int depth) {
  std::uniform_int_distribution<int> pick(0, 9);
  auto nasty = [&] {
    return json::parse(
        kNasty[std::uniform_int_distribution<std::size_t>(0, kNasty.size() - 1)(rng)], {},
        {.allow_invalid_utf8 = true});
  };
  if (v.is_object() && !v.as_object().empty() && depth < 8) {
    json::object& o = v.as_object();
    auto it = o.begin();
    std::advance(it, std::uniform_int_distribution<std::size_t>(0, o.size() - 1)(rng));
    switch (pick(rng)) {
      case 0:
        o.erase(it);
        return;
      case 1:
        o[kKeys[std::uniform_int_distribution<std::size_t>(0, kKeys.size() - 1)(rng)]] = nasty();
        return;
      case 2:
        it->value() = nasty();
        return;
      default:
        mutate_value(it->value(), rng, depth + 1);
        return;
    }
  }
  if (v.is_array() && !v.as_array().empty() && depth < 8) {
    json::array& a = v.as_array();
    const std::size_t i = std::uniform_int_distribution<std::size_t>(0, a.size() - 1)(rng);
    switch (pick(rng)) {
      case 0:
        a.erase(a.begin() + static_cast<std::ptrdiff_t>(i));
        return;
      case 1:
        a.push_back(a[i]);
        return;
      case 2:
        a[i] = nasty();
        return;
      default:
        mutate_value(a[i], rng, depth + 1);
        return;
    }
  }
  if (v.is_number() && pick(rng) < 5) {
    const double d = v.to_number<double>();
    const double factors[] = {-1.0, 0.0, 10.0, 1e-6, 1e6, 0.5, 1.0000001};
    v = d * factors[std::uniform_int_distribution<int>(0, 6)(rng)];
    return;
  }
  v = nasty();
}

// Byte-level mutations on the text.
std::string mutate_text(std::string s, std::mt19937_64& rng) {
  if (s.empty()) return "{";
  std::uniform_int_distribution<std::size_t> at(0, s.size() - 1);
  switch (std::uniform_int_distribution<int>(0, 5)(rng)) {
    case 0:
      s[at(rng)] = static_cast<char>(std::uniform_int_distribution<int>(0, 255)(rng));
      break;
    case 1:
      s.erase(at(rng), std::uniform_int_distribution<std::size_t>(1, 16)(rng));
      break;
    case 2: {
      const std::size_t a = at(rng), n = std::uniform_int_distribution<std::size_t>(1, 64)(rng);
      s.insert(at(rng), s.substr(a, n));
      break;
    }
    case 3:
      s.resize(at(rng));
      break;
    case 4:
      s.insert(at(rng),
               std::string(1, "{}[],:\"\\0e-+."[std::uniform_int_distribution<int>(0, 13)(rng)]));
      break;
    default:
      s += s.substr(at(rng));
      break;
  }
  return s;
}

std::size_t fuzz_inputs() {
  if (const char* e = std::getenv("SPINVAR_FUZZ_INPUTS"); e && *e) return std::stoul(e);
  return 100000;
}

}  // namespace

TEST_CASE("fuzzed study and model files: read or refused by name, never a crash", "[fuzz]") {
  const PluginRegistry reg({std::string(SPINVAR_BINARY_DIR) + "/plugins"});
  std::map<std::string, ParameterSet> cache;
  for (const char* name : {"double_pendulum", "governor"})
    cache[name] = Model(reg.load(name)).parameters();
  const ParametersOf parameters_of = [&](const std::string& name) {
    const auto it = cache.find(name);
    if (it == cache.end()) throw InputError("", "", "no plugin '" + name + "'");
    return it->second;
  };

  // The corpus: every shipped study and model.
  std::vector<std::pair<std::string, std::string>> corpus;  // kind, text
  for (const char* folder : {"studies", "models"})
    for (const auto& e : fs::directory_iterator(fs::path(SPINVAR_SOURCE_DIR) / folder))
      if (e.path().extension() == ".json") corpus.push_back({folder, read(e.path())});
  REQUIRE(corpus.size() >= 10);

  const Scratch dir;
  // Model files are read from the study's folder: give the mutants one to find.
  fs::create_directories(dir.dir() / "models");
  fs::copy_file(fs::path(SPINVAR_SOURCE_DIR) / "models" / "governor.json",
                dir.dir() / "models" / "governor.json");
  fs::copy_file(fs::path(SPINVAR_SOURCE_DIR) / "models" / "double_pendulum.json",
                dir.dir() / "models" / "double_pendulum.json");
  fs::create_directories(dir.dir() / "studies");
  const fs::path file = dir.dir() / "studies" / "mutant.json";

  std::mt19937_64 rng(20261213);
  const std::size_t n = fuzz_inputs();
  std::size_t read_ok = 0, refused = 0;
  std::vector<std::string> bad;  // inputs whose error broke the rules, for the report
  for (std::size_t i = 0; i < n && bad.size() < 5; ++i) {
    const auto& [kind, text] = corpus[i % corpus.size()];
    std::string mutant;
    if (i % 3 == 2) {
      mutant = mutate_text(text, rng);
    } else {
      json::value doc = json::parse(text);
      const int rounds = std::uniform_int_distribution<int>(1, 3)(rng);
      for (int k = 0; k < rounds; ++k) mutate_value(doc, rng, 0);
      mutant = json::serialize(doc);
    }
    { std::ofstream(file, std::ios::binary | std::ios::trunc) << mutant; }
    try {
      if (kind == "models") {
        load_model_file(file, i % 2 ? "governor" : "double_pendulum",
                        cache[i % 2 ? "governor" : "double_pendulum"]);
      } else {
        const std::string k = study_kind(file);
        if (k == "sweep")
          load_study(file, parameters_of);
        else if (k == "accuracy")
          load_accuracy_study(file, parameters_of);
        else
          load_design_study(file, parameters_of);
      }
      ++read_ok;
    } catch (const InputError& e) {
      ++refused;
      const std::string what = e.what();
      // Named: the file always; and where in it, unless the file as a whole is not JSON.
      const bool names_file = what.rfind(file.string() + ": ", 0) == 0;
      const bool whole = what.find("not valid JSON") != std::string::npos ||
                         what.find("top level") != std::string::npos ||
                         what.find("is empty") != std::string::npos;
      const bool missing = what.find("missing field") != std::string::npos ||
                           what.find("unknown key") != std::string::npos;
      const bool located =
          !e.json_path().empty() || whole || missing || what.find(" at line ") != std::string::npos;
      if (!names_file || !located) bad.push_back(what + "\n  input: " + mutant.substr(0, 400));
    } catch (const std::exception& e) {
      bad.push_back(std::string("not an InputError: ") + e.what() +
                    "\n  input: " + mutant.substr(0, 400));
    }
  }
  for (const auto& b : bad) UNSCOPED_INFO(b);
  CHECK(bad.empty());
  CHECK(read_ok + refused >= n);
  // Both kinds of outcome happen: the fuzzer is not only producing garbage.
  CHECK(read_ok > n / 100);
  CHECK(refused > n / 2);
}

}  // namespace spinvar::test
