// A simulation CSV read back as numbers (tests only): the header line, then each row's fields.
#pragma once

#include <sstream>
#include <string>
#include <vector>

namespace boostdesign::testing {

struct CsvRows {
  std::string header;
  std::vector<std::vector<double>> rows;  // t, iL, vo, vin, iload, sigma, ...
};

inline CsvRows parse_csv_rows(const std::string& text) {
  CsvRows c;
  std::istringstream in(text);
  std::getline(in, c.header);
  for (std::string line; std::getline(in, line);) {
    std::vector<double> row;
    std::istringstream fields(line);
    for (std::string f; std::getline(fields, f, ',');) row.push_back(std::stod(f));
    c.rows.push_back(row);
  }
  return c;
}

}  // namespace boostdesign::testing
