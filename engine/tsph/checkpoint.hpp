#pragma once
// Checkpoints: the full state of a run (real particles, virtual-cell connectivity, time, step,
// the scene text and overrides, the time series so far) in one binary file, written atomically
// (temporary file, fsync, rename: the previous checkpoint stays intact until the new one is
// complete). Host-only, plain std types.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace tsph {

struct Checkpoint {
  std::map<std::string, std::string> text;                  // scene file, scene text, ...
  std::map<std::string, std::vector<double>> reals;         // named double arrays
  std::map<std::string, std::vector<std::int64_t>> integers;  // named integer arrays

  const std::vector<double>& real(const std::string& key) const;
  const std::vector<std::int64_t>& integer(const std::string& key) const;
  const std::string& string(const std::string& key) const;
};

/// Writes `c` to `path` atomically. Throws std::runtime_error on failure.
void write_checkpoint(const std::string& path, const Checkpoint& c);
/// Reads a checkpoint; throws std::runtime_error naming the file and what is wrong.
Checkpoint read_checkpoint(const std::string& path);

/// The checkpoint file of a run directory.
std::string checkpoint_path(const std::string& out_dir);

}  // namespace tsph
