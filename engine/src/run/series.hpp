#pragma once
// A time series kept as rows with named columns: written as CSV, saved in checkpoints, read
// back by column name.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "tsph/checkpoint.hpp"
#include "tsph/output.hpp"
#include "tsph/run_record.hpp"

namespace tsph::detail {

struct Series {
  std::string name;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;

  void add(std::vector<double> row) { rows.push_back(std::move(row)); }
  /// The index of column `c`; a name the series does not have is a programming error.
  std::size_t column(const std::string& c) const {
    for (std::size_t k = 0; k < columns.size(); ++k)
      if (columns[k] == c) return k;
    throw std::logic_error("series " + name + " has no column " + c);
  }
  /// Column `c` of every row.
  std::vector<double> values(const std::string& c) const {
    const std::size_t k = column(c);
    std::vector<double> v;
    v.reserve(rows.size());
    for (const auto& r : rows) v.push_back(r[k]);
    return v;
  }
  void write(const std::filesystem::path& dir) const {
    CsvSeries csv(columns);
    for (const auto& r : rows) csv.add_row(r);
    csv.write((dir / (name + ".csv")).string());
  }
  void record(RunRecord& r) const { r.series.push_back({name, columns, rows}); }
  void save(Checkpoint& c) const {
    std::vector<double> flat;
    for (const auto& r : rows) flat.insert(flat.end(), r.begin(), r.end());
    c.reals["series." + name] = flat;
  }
  void restore(const Checkpoint& c) {
    const auto& flat = c.real("series." + name);
    if (flat.size() % columns.size() != 0)
      throw CheckpointError("the checkpoint does not fit this scene: series." + name + " has " +
                            std::to_string(flat.size()) + " values, not rows of " +
                            std::to_string(columns.size()));
    rows.clear();
    for (std::size_t i = 0; i + columns.size() <= flat.size(); i += columns.size())
      rows.emplace_back(flat.begin() + i, flat.begin() + i + columns.size());
  }
};

}  // namespace tsph::detail
