#pragma once
// Plain-text tables for the terminal.
#include <ostream>
#include <string>
#include <vector>

namespace spinvar {

// Writes `rows` (the first is the header; every row as long as it) in columns two spaces apart,
// column i right-aligned where right[i] (numbers) and left-aligned otherwise; no trailing blanks.
void print_table(std::ostream& os, const std::vector<std::vector<std::string>>& rows,
                 const std::vector<bool>& right);

// Four significant digits, but no exponent for large values such as 3286 or 12345; "-" for NaN
// and infinity.
std::string table_number(double x);

}  // namespace spinvar
