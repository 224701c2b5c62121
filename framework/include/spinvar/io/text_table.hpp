#pragma once
// Plain text for the terminal: tables, their numbers and counts.
#include <cstddef>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace spinvar {

// Writes `rows` (the first is the header; every row as long as it) in columns two spaces apart,
// column i right-aligned where right[i] (numbers) and left-aligned otherwise; no trailing blanks.
void print_table(std::ostream& os, const std::vector<std::vector<std::string>>& rows,
                 const std::vector<bool>& right);

// Four significant digits, but no exponent for large values such as 3286 or 12345; "-" for NaN
// and infinity.
std::string table_number(double x);

// "1 mode", "3 modes": a count with its noun in the number it takes; `plural` for nouns that
// do not take an s ("1 analysis", "2 analyses").
std::string counted(std::size_t n, std::string_view singular, std::string_view plural = {});

}  // namespace spinvar
