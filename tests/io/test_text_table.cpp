// text_table.hpp: counts with their nouns in the right number.
#include <catch2/catch.hpp>

#include "spinvar/io/text_table.hpp"

TEST_CASE("counted: the singular for one, the plural otherwise", "[text_table]") {
  using spinvar::counted;
  CHECK(counted(1, "mode") == "1 mode");
  CHECK(counted(0, "mode") == "0 modes");
  CHECK(counted(2, "thread") == "2 threads");
  CHECK(counted(1, "analysis", "analyses") == "1 analysis");
  CHECK(counted(3, "analysis", "analyses") == "3 analyses");
  CHECK(counted(1, "method run") == "1 method run");
  CHECK(counted(12345678901ull, "sample") == "12345678901 samples");
}
