#pragma once
// A run's results in memory, for a caller that does not read the run folder (the Python module):
// the same series and final real snapshot the folder's files hold, bit for bit.
#include <string>
#include <vector>

#include "tsph/output.hpp"

namespace tsph {

struct RunRecord {
  /// One time series as its <name>.csv holds it: the header's columns, then one row per sample.
  struct Series {
    std::string name;  // "energy", "probes", "sif"
    std::vector<std::string> columns;
    std::vector<std::vector<double>> rows;
  };
  std::vector<Series> series;  // in the order the run's observers keep them
  /// The real particles as the last snapshots/real_<step>.vtp holds them (taken even when the
  /// run writes no files); n = 0 when the run took no snapshot.
  Snapshot last_snapshot;
};

}  // namespace tsph
