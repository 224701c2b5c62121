// The JSON printer: readable layout, exact doubles that stay doubles, no NaN.
#include <boost/json.hpp>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "spinvar/io/json_writer.hpp"

namespace json = boost::json;
using namespace spinvar;

TEST_CASE("json_writer: short containers on one line, long ones indented", "[json_writer]") {
  json::object o;
  o["a"] = 1;
  o["b"] = json::array{1.0, 2.5, 0.1};
  o["c"] = json::object{{"x", true}, {"y", nullptr}};
  o["d"] = json::array{json::object{{"k", "v"}}};
  o["e"] = json::array{};
  CHECK(json_text(o) ==
        "{\n"
        "  \"a\": 1,\n"
        "  \"b\": [1.0, 2.5, 0.1],\n"
        "  \"c\": {\"x\": true, \"y\": null},\n"
        "  \"d\": [\n"
        "    {\"k\": \"v\"}\n"
        "  ],\n"
        "  \"e\": []\n"
        "}\n");
  json::array longer;
  for (int i = 0; i < 40; ++i) longer.push_back(i);
  const std::string text = json_text(json::object{{"n", longer}});
  CHECK(text.find("\n    0,\n") != std::string::npos);
  CHECK(json::parse(text).at("n").as_array() == longer);
}

TEST_CASE("json_writer: doubles round-trip and NaN is null", "[json_writer]") {
  CHECK(json_text(0.1 + 0.2) == "0.30000000000000004\n");
  CHECK(json_text(2.0) == "2.0\n");  // stays a double when read back
  CHECK(json_text(1e300) == "1e+300\n");
  CHECK(json_text(std::nan("")) == "null\n");
  CHECK(json_number(INFINITY).is_null());
  CHECK(json_number(1.5).as_double() == 1.5);
  std::string out = "x = ";
  write_json(out, json::array{1, "two"});
  CHECK(out == "x = [1, \"two\"]");
}
