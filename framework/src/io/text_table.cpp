#include "spinvar/io/text_table.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace spinvar {

std::string table_number(double x) {
  if (!std::isfinite(x)) return "-";
  std::ostringstream s;
  if (std::fabs(x) >= 1e4 && std::fabs(x) < 1e12)
    s << std::fixed << std::setprecision(0) << x;
  else
    s << std::setprecision(4) << x;
  return s.str();
}

std::string counted(std::size_t n, std::string_view singular, std::string_view plural) {
  std::string s = std::to_string(n) + " ";
  if (n == 1) return s.append(singular);
  if (plural.empty()) return s.append(singular).append("s");
  return s.append(plural);
}

void print_table(std::ostream& os, const std::vector<std::vector<std::string>>& rows,
                 const std::vector<bool>& right) {
  if (rows.empty()) return;
  std::vector<std::size_t> width(rows.front().size(), 0);
  for (const auto& row : rows)
    for (std::size_t i = 0; i < row.size() && i < width.size(); ++i)
      width[i] = std::max(width[i], row[i].size());
  for (const auto& row : rows) {
    std::string line;
    for (std::size_t i = 0; i < row.size() && i < width.size(); ++i) {
      std::string pad(width[i] - row[i].size(), ' ');
      const bool r = i < right.size() && right[i];
      line += (i ? "  " : "") + (r ? pad + row[i] : row[i] + pad);
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    os << line << '\n';
  }
}

}  // namespace spinvar
