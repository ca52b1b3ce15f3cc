// particles.points_file: a polygon body's real particles read from a CSV file, a header line of
// column names (x_m, y_m and optionally volume_m2, in any order), then one particle per line.
// Lines starting with '#' and blank lines are skipped. Every error names the CSV file and line.
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "steps.hpp"

namespace tsph::detail {

namespace {

constexpr double MAX_POINTS = 5e7;  // as a scene's layout (scene/reader.hpp)

std::string trimmed(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

std::vector<std::string> fields_of(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string f; std::getline(ss, f, ',');) out.push_back(trimmed(f));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

}  // namespace

std::string points_file_path(const Scene& scene) {
  const std::filesystem::path p(scene.particles.points_file);
  if (p.is_absolute()) return p.string();
  return (std::filesystem::path(scene.file).parent_path() / p).lexically_normal().string();
}

PointsFile read_points_file(const Scene& scene) {
  const std::string key = "particles.points_file";
  const std::string path = points_file_path(scene);
  std::ifstream in(path);
  if (!in)
    throw SceneError(scene.file, scene.line_of(key), key,
                     "cannot open " + path + ": " + std::strerror(errno) +
                         " (a relative path is taken from the scene file's folder)");
  const auto fail = [&](int line, const std::string& what) {
    throw SceneError(path, line, key, what);
  };
  PointsFile pf;
  int col_x = -1, col_y = -1, col_v = -1;
  std::size_t columns = 0;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string t = trimmed(line);
    if (t.empty() || t[0] == '#') continue;
    const auto f = fields_of(t);
    if (columns == 0) {  // the header
      for (std::size_t k = 0; k < f.size(); ++k) {
        int* col = f[k] == "x_m"         ? &col_x
                   : f[k] == "y_m"       ? &col_y
                   : f[k] == "volume_m2" ? &col_v
                                         : nullptr;
        if (!col)
          fail(number, "the header has the column \"" + f[k] +
                           "\"; the columns are x_m, y_m and optionally volume_m2");
        if (*col >= 0) fail(number, "the header names \"" + f[k] + "\" twice");
        *col = int(k);
      }
      if (col_x < 0 || col_y < 0)
        fail(number, "the header must name the columns x_m and y_m (and optionally volume_m2)");
      columns = f.size();
      continue;
    }
    if (f.size() != columns)
      fail(number,
           "has " + std::to_string(f.size()) + " values, the header " + std::to_string(columns));
    double v[3] = {0, 0, 0};
    for (std::size_t k = 0; k < columns; ++k) {
      const char* s = f[k].c_str();
      char* end = nullptr;
      const double x = std::strtod(s, &end);
      if (f[k].empty() || *end != '\0' || !std::isfinite(x))
        fail(number, "value " + std::to_string(k + 1) + " \"" + f[k] + "\" is not a finite number");
      v[int(k) == col_x ? 0 : int(k) == col_y ? 1 : 2] = x;
    }
    if (col_v >= 0 && !(v[2] > 0)) fail(number, "has a volume_m2 that is not > 0");
    pf.x.push_back(v[0]);
    pf.y.push_back(v[1]);
    if (col_v >= 0) pf.volume.push_back(v[2]);
    pf.line.push_back(number);
    if (double(pf.x.size()) > MAX_POINTS)
      fail(number, "has more than the 5e7 particles a scene may have");
  }
  if (columns == 0) fail(0, "has no header line (x_m, y_m and optionally volume_m2)");
  if (pf.x.size() < 3) fail(0, "has " + std::to_string(pf.x.size()) + " particles; a body needs 3");
  return pf;
}

}  // namespace tsph::detail
