#pragma once
// The engine's CSV outputs (energy.csv, probes.csv, …) read back by column name, for the tests.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace tsph::testing {

/// A CSV file with a header row, by column name.
struct Table {
  std::vector<std::string> names;  // the header, in order
  std::map<std::string, std::vector<double>> col;
  std::size_t rows = 0;
  const std::vector<double>& operator[](const std::string& name) const {
    const auto it = col.find(name);
    if (it == col.end()) throw std::runtime_error("no column " + name);
    return it->second;
  }
};

/// Every data row must have one value per header column.
inline Table read_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  Table t;
  std::string line;
  std::getline(in, line);
  std::stringstream hs(line);
  for (std::string f; std::getline(hs, f, ',');) t.names.push_back(f);
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::size_t k = 0;
    for (std::string f; std::getline(ls, f, ','); ++k)
      if (k < t.names.size()) t.col[t.names[k]].push_back(std::stod(f));
    EXPECT_EQ(k, t.names.size()) << path << ": " << line;
    ++t.rows;
  }
  return t;
}

}  // namespace tsph::testing
