// The JSON input reader's numbers: every double of a study or model file is the correctly
// rounded value of its text (as strtod reads it), nested in objects and arrays, in any notation.
#include <boost/json.hpp>
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "io/json_reader.hpp"
#include "support/scratch.hpp"

namespace json = boost::json;

TEST_CASE("json_reader: doubles are read correctly rounded, as strtod reads them",
          "[json_reader]") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mantissa(1.0, 10.0);
  std::uniform_int_distribution<int> exponent(-12, 12), digits(1, 17);
  std::vector<std::string> texts;
  std::string doc = "{\"a\": {\"deep\": [";
  for (int i = 0; i < 4000; ++i) {
    char buf[64];
    std::snprintf(buf, sizeof buf, i % 2 ? "%.*e" : "%.*g", digits(rng),
                  mantissa(rng) * std::pow(10.0, exponent(rng)));
    texts.emplace_back(buf);
    doc += (i ? ", " : "") + texts.back();
  }
  doc += "]}, \"b\": 0.06, \"c\": [1, 2.5e-3, {\"d\": 0.7}]}";
  const spinvar::test::Scratch dir;
  const json::object o = spinvar::detail::parse_object_file(dir.write("numbers.json", doc));
  const json::array& a = o.at("a").at("deep").as_array();
  REQUIRE(a.size() == texts.size());
  int integers = 0;
  for (std::size_t i = 0; i < texts.size(); ++i) {
    INFO(texts[i]);
    if (a[i].is_int64()) {  // "%.1g" of a whole number: an integer, exact as it is
      ++integers;
      CHECK(static_cast<double>(a[i].get_int64()) == std::strtod(texts[i].c_str(), nullptr));
      continue;
    }
    REQUIRE(a[i].is_double());
    CHECK(a[i].get_double() == std::strtod(texts[i].c_str(), nullptr));
  }
  CHECK(integers < 400);
  CHECK(o.at("b").as_double() == std::strtod("0.06", nullptr));
  CHECK(o.at("c").as_array()[0].as_int64() == 1);
  CHECK(o.at("c").as_array()[1].as_double() == std::strtod("2.5e-3", nullptr));
  CHECK(o.at("c").as_array()[2].at("d").as_double() == std::strtod("0.7", nullptr));
}
