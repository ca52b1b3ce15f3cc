#include "tsph/run_folder.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "tsph/scene.hpp"

namespace tsph {

namespace fs = std::filesystem;

RunFolder::RunFolder(const std::string& dir, Mode mode) {
  const std::string opt = mode == Mode::Resume ? "--resume" : "--out";
  auto refuse = [&](const std::string& what) {
    throw SceneError(opt, 0, "", "'" + dir + "' " + what);
  };
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) refuse("cannot be created: " + ec.message());
  if (!fs::is_directory(dir)) refuse("is not a folder");
  const std::string lock = (fs::path(dir) / LOCK).string();
  fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) refuse(std::string("cannot hold its lock file: ") + std::strerror(errno));
  struct flock l {};
  l.l_type = F_WRLCK;
  l.l_whence = SEEK_SET;
  if (::fcntl(fd_, F_SETLK, &l) != 0) {
    struct flock who {};
    who.l_type = F_WRLCK;
    who.l_whence = SEEK_SET;
    const bool known = ::fcntl(fd_, F_GETLK, &who) == 0 && who.l_type != F_UNLCK;
    ::close(fd_);
    fd_ = -1;
    refuse("is in use by another tsph run" +
           (known ? " (process " + std::to_string(who.l_pid) + ")" : std::string()) +
           "; wait for it to end, or give another folder");
  }
  std::vector<fs::path> others;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().filename() != LOCK) others.push_back(e.path());
  if (mode == Mode::Fresh && !others.empty()) {
    ::close(fd_);
    fd_ = -1;
    refuse("holds another run's files (" + others.front().filename().string() +
           (others.size() > 1 ? " and " + std::to_string(others.size() - 1) + " more" : "") +
           "); give an empty or new folder, --overwrite to clear it, or --resume to continue "
           "the run in it");
  }
  if (mode == Mode::Overwrite)
    for (const auto& p : others) {
      fs::remove_all(p, ec);
      if (ec) refuse("cannot be cleared: " + p.string() + ": " + ec.message());
    }
  if (mode == Mode::Resume)  // a write killed between its temporary file and the rename
    for (const auto& sub : {fs::path(dir), fs::path(dir) / "snapshots"})
      for (const auto& e : fs::directory_iterator(sub, ec))
        if (e.path().filename().string().find(".tmp.") != std::string::npos)
          fs::remove(e.path(), ec);
}

RunFolder::~RunFolder() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace tsph
