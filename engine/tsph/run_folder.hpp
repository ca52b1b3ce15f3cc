#pragma once
// A run's output folder (docs/run_folder.md): locked for the run's lifetime, and never mixed
// with another run's files. Host-only.
#include <string>

namespace tsph {

class RunFolder {
 public:
  enum class Mode {
    Fresh,      // refuse a folder that holds anything but its lock file
    Overwrite,  // clear such a folder first (--overwrite)
    Resume      // continue the run in it: keep its files, remove a killed write's temporaries
  };
  /// Creates `dir` if missing and takes its lock (DIR/run.lock, a POSIX record lock, released
  /// when the process ends however it ends), then applies `mode`. Throws SceneError with the
  /// file "--out" (or "--resume") naming what is wrong: another process holds the lock, the
  /// folder holds another run's files, or it cannot be created.
  RunFolder(const std::string& dir, Mode mode);
  ~RunFolder();
  RunFolder(const RunFolder&) = delete;
  RunFolder& operator=(const RunFolder&) = delete;

  static constexpr const char* LOCK = "run.lock";

 private:
  int fd_ = -1;
};

}  // namespace tsph
