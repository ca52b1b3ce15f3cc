#pragma once
// Checkpoints: the full state of a run (real particles, virtual-cell connectivity, time, step,
// the scene text and overrides, the time series so far) in one binary file, written atomically
// (temporary file, fsync, rename: the previous checkpoint stays intact until the new one is
// complete), with a format version and a CRC-32 over the payload. Host-only, plain std types.
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace tsph {

/// A checkpoint that cannot be resumed: damaged, of another format version, or not of this
/// scene. The command line refuses it (exit 2) with the message.
struct CheckpointError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Checkpoint {
  std::map<std::string, std::string> text;                  // scene file, scene text, ...
  std::map<std::string, std::vector<double>> reals;         // named double arrays
  std::map<std::string, std::vector<std::int64_t>> integers;  // named integer arrays

  const std::vector<double>& real(const std::string& key) const;
  const std::vector<std::int64_t>& integer(const std::string& key) const;
  const std::string& string(const std::string& key) const;
};

/// The file's bytes: magic, format version, payload length, payload, CRC-32 of the payload.
std::string serialise_checkpoint(const Checkpoint& c);
/// Writes `c` to `path` atomically. Throws std::runtime_error on failure.
void write_checkpoint(const std::string& path, const Checkpoint& c);
/// Parses a checkpoint file's bytes (`path` names it in messages): a wrong magic, version,
/// length or checksum, or a count past the end, throws std::runtime_error naming what failed.
Checkpoint parse_checkpoint(const std::string& data, const std::string& path);
/// Reads a checkpoint; throws std::runtime_error naming the file and what is wrong.
Checkpoint read_checkpoint(const std::string& path);

/// The checkpoint file of a run directory.
std::string checkpoint_path(const std::string& out_dir);

}  // namespace tsph
