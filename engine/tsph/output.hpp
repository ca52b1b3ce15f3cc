#pragma once
// Host-side output: ParaView files (.vtp snapshots, .pvd index), CSV time series, the run summary
// (JSON) and the terminal progress line. Plain std types only: device code may include this.
//
// Every file is written whole through write_file_atomic, so an interrupted run leaves either the
// previous version of a file or the new one, never a half-written one. Doubles are written in the
// shortest form that reads back to the same bits (std::to_chars, locale-independent); non-finite
// values appear as nan / inf / -inf in CSV and as null in JSON.
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace tsph {

/// Writes `content` to `path.tmp.<pid>` in the same directory, flushes and fsyncs it, then
/// renames it over `path`. On failure removes the temporary and throws std::runtime_error naming
/// the path and the errno text.
void write_file_atomic(const std::string& path, const std::string& content);

/// Shortest decimal text that parses back to exactly `value`.
std::string format_double(double value);

/// One particle snapshot. Coordinates and vector components at or beyond `dim` may be left
/// empty (written as 0), as may any tensor component; every non-empty array has `n` entries.
struct Snapshot {
  int dim = 3;
  std::size_t n = 0;
  std::vector<double> x, y, z;
  std::vector<std::pair<std::string, std::vector<double>>> scalars;
  std::vector<std::pair<std::string, std::array<std::vector<double>, 3>>> vectors;
  /// 3 × 3 tensors, row-major (xx, xy, xz, yx, yy, yz, zx, zy, zz): ParaView's 9-component form.
  std::vector<std::pair<std::string, std::array<std::vector<double>, 9>>> tensors;
  std::vector<std::pair<std::string, std::vector<std::int64_t>>> integers;  // Int64 arrays
};

/// VTK XML PolyData, one vertex cell per point, point data as Float64 (and Int64) arrays. The
/// values are appended as base64 of the raw doubles: exact, compact, and NaN/±inf survive (VTK's
/// ASCII parser reads "-inf" as +inf). Throws std::invalid_argument on inconsistent sizes.
void write_vtp(const std::string& path, const Snapshot& snapshot);

/// ParaView collection (.pvd) naming the snapshots of a run with their times.
class PvdIndex {
 public:
  /// `file` is relative to the directory of the .pvd.
  void add(double time, const std::string& file);
  void write(const std::string& path) const;
  std::size_t size() const { return entries_.size(); }

 private:
  std::vector<std::pair<double, std::string>> entries_;
};

/// Time series kept in memory and written as CSV (header line of column names, one row per
/// sample), at the end of a run or at checkpoints.
class CsvSeries {
 public:
  /// Column names must be non-empty and free of commas, quotes and line breaks.
  explicit CsvSeries(std::vector<std::string> columns);
  /// Throws std::invalid_argument unless the row has one value per column.
  void add_row(const std::vector<double>& row);
  void write(const std::string& path) const;
  std::string to_csv() const;
  std::size_t rows() const { return values_.size() / columns_.size(); }
  const std::vector<std::string>& columns() const { return columns_; }

 private:
  std::vector<std::string> columns_;
  std::vector<double> values_;  // row-major
};

struct RunSummary {
  long steps = 0;
  double wall_s = 0;
  std::size_t real_particles = 0, virtual_particles = 0;
  std::string backend;
  int threads = 0;
  double particle_steps_per_s = 0;
  double simulated_time_s = 0;
  double dt_s = 0;
  std::string scene;
  std::string status = "ok";  // "ok" or "failed"
  std::string message;
  std::vector<std::pair<std::string, double>> errors;  // relative L2 in percent, by quantity
  std::vector<std::pair<std::string, double>> extra;
  std::vector<std::string> warnings;
};

/// JSON object with the fields of RunSummary; `errors` and `extra` become objects.
void write_summary_json(const std::string& path, const RunSummary& summary);
std::string summary_json(const RunSummary& summary);

/// `step 1234/5000  t = 1.23e-02 s  5678 steps/s  ETA 12 s`, then `  E = 1.234567e+00` when
/// `energy` is finite.
std::string progress_text(long step, long total_steps, double t, double steps_per_s,
                          double energy = std::numeric_limits<double>::quiet_NaN());

/// Progress on stderr. On a terminal, one self-overwriting line, at most about 4 updates a second;
/// anywhere else (a batch log, a pipe), one full line every `log_every_s` seconds (LAMMPS' thermo
/// output), so a short run writes nothing and a long one a few lines a minute.
class ProgressLine {
 public:
  /// `terminal`: 1 or 0 to say what stderr is, -1 to ask isatty.
  ProgressLine(long total_steps, bool enabled, double log_every_s = 10.0, int terminal = -1);
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  /// `energy()` (the total energy) is called only when a line is printed.
  template <class Energy>
  void update(long step, double t, const Energy& energy) {
    if (!enabled_ || !due(step, t)) return;
    print(step, t, energy());
  }
  void update(long step, double t) {
    update(step, t, [] { return std::numeric_limits<double>::quiet_NaN(); });
  }
  /// Prints the last state and ends the line (terminal; in a log only if a line was printed);
  /// idempotent. `energy()` as for update.
  template <class Energy>
  void finish(const Energy& energy) {
    finish_with(enabled_ && first_step_ >= 0 && (terminal_ || printed_)
                    ? energy()
                    : std::numeric_limits<double>::quiet_NaN());
  }
  void finish() { finish_with(std::numeric_limits<double>::quiet_NaN()); }
  bool active() const { return enabled_; }

 private:
  using Clock = std::chrono::steady_clock;
  bool due(long step, double t);
  void print(long step, double t, double energy);
  void finish_with(double energy);

  long total_steps_;
  bool enabled_, terminal_;
  double log_every_s_;
  bool printed_ = false;
  Clock::time_point start_, last_print_;
  long first_step_ = -1;
  long last_step_ = 0;
  double last_t_ = 0;
};

}  // namespace tsph
