// Compares two methods' rows of a study's long-form CSV: for every (case, speed, mode, quantity) of
// method A, method B's row must exist, both must be `ok`, and each named column must agree to a
// relative tolerance. For scripts that cannot do floating-point arithmetic (out_of_tree.cmake).
//   spinvar_csv_agree FILE METHOD_A METHOD_B TOLERANCE COLUMN...
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string cell;
  while (std::getline(s, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 6) {
    std::cerr << "usage: " << argv[0] << " FILE METHOD_A METHOD_B TOLERANCE COLUMN...\n";
    return 2;
  }
  std::ifstream in(argv[1]);
  std::string line;
  if (!in || !std::getline(in, line)) {
    std::cerr << argv[1] << ": cannot read a header line\n";
    return 2;
  }
  const std::vector<std::string> header = split(line);
  auto column = [&](const std::string& name) {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    std::cerr << argv[1] << ": no column '" << name << "'\n";
    std::exit(2);
  };
  const std::size_t c_case = column("case"), c_speed = column("speed"), c_mode = column("mode"),
                    c_method = column("method"), c_status = column("status");
  const std::string a = argv[2], b = argv[3];
  const double tol = std::stod(argv[4]);
  std::vector<std::size_t> values;
  for (int i = 5; i < argc; ++i) values.push_back(column(argv[i]));
  // The quantity column: rows of different quantities are different rows.
  std::size_t c_quantity = header.size();
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == "quantity") c_quantity = i;
  using Key = std::tuple<std::string, std::string, std::string, std::string>;
  std::map<Key, std::vector<std::string>> rows_a, rows_b;
  while (std::getline(in, line)) {
    const std::vector<std::string> row = split(line);
    if (row.size() != header.size()) {
      std::cerr << argv[1] << ": a row of " << row.size() << " cells, the header has "
                << header.size() << "\n";
      return 1;
    }
    const Key key{row[c_case], row[c_speed], row[c_mode],
                  c_quantity < row.size() ? row[c_quantity] : "frequency"};
    if (row[c_method] == a) rows_a[key] = row;
    if (row[c_method] == b) rows_b[key] = row;
  }
  if (rows_a.empty()) {
    std::cerr << argv[1] << ": no rows of method " << a << "\n";
    return 1;
  }
  int bad = 0;
  for (const auto& [key, ra] : rows_a) {
    const auto [c, speed, mode, quantity] = key;
    const auto it = rows_b.find(key);
    const std::string where =
        "case " + c + ", speed " + speed + ", mode " + mode + ", quantity " + quantity;
    if (it == rows_b.end()) {
      std::cerr << where << ": no " << b << " row\n";
      ++bad;
      continue;
    }
    const std::vector<std::string>& rb = it->second;
    if (ra[c_status] != "ok" || rb[c_status] != "ok") {
      std::cerr << where << ": status " << ra[c_status] << " and " << rb[c_status] << "\n";
      ++bad;
      continue;
    }
    for (std::size_t v : values) {
      const double x = std::stod(ra[v]), y = std::stod(rb[v]);
      if (!(std::abs(x - y) <= tol * std::max(std::abs(x), std::abs(y)))) {
        std::cerr << where << ": " << header[v] << " " << ra[v] << " (" << a << ") against "
                  << rb[v] << " (" << b << ")\n";
        ++bad;
      }
    }
  }
  std::cout << rows_a.size() << " rows compared, " << bad << " disagree\n";
  return bad == 0 ? 0 : 1;
}
