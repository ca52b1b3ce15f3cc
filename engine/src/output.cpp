#include "tsph/output.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace tsph {

namespace {

[[noreturn]] void throw_errno(const std::string& what, const std::string& path, int err) {
  throw std::runtime_error(what + " '" + path + "': " + std::strerror(err));
}

std::string parent_directory(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

void append_double(std::string& out, double value) {
  char buf[32];
  const auto result = std::to_chars(buf, buf + sizeof buf, value);
  out.append(buf, result.ptr);
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

void check_size(const std::vector<double>& v, std::size_t n, const std::string& name) {
  if (v.size() != n) {
    throw std::invalid_argument("write_vtp: '" + name + "' has " + std::to_string(v.size()) +
                                " values for " + std::to_string(n) + " points");
  }
}

// A component at or beyond the dimension may be empty (zeros); any other must have n values.
void check_optional(const std::vector<double>& v, std::size_t n, bool required,
                    const std::string& name) {
  if (required || !v.empty()) check_size(v, n, name);
}

double component(const std::vector<double>& v, std::size_t i) {
  return v.empty() ? 0.0 : v[i];
}

std::string base64(const unsigned char* data, std::size_t size) {
  static const char ALPHABET[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (std::size_t i = 0; i < size; i += 3) {
    const std::size_t left = size - i;
    const unsigned b = (unsigned(data[i]) << 16) | (left > 1 ? unsigned(data[i + 1]) << 8 : 0u) |
                       (left > 2 ? unsigned(data[i + 2]) : 0u);
    out += ALPHABET[(b >> 18) & 63];
    out += ALPHABET[(b >> 12) & 63];
    out += left > 1 ? ALPHABET[(b >> 6) & 63] : '=';
    out += left > 2 ? ALPHABET[b & 63] : '=';
  }
  return out;
}

// The appended block of a .vtp: each array is base64(UInt64 byte count) followed by
// base64(raw values), as VTK's own writer lays it out; `offset` counts characters after the '_'.
class AppendedArrays {
 public:
  // Returns the DataArray element that refers to the values.
  template <class T>
  std::string add(const std::vector<T>& values, const std::string& type, const std::string& name,
                  int components) {
    std::string element = "<DataArray type=\"" + type + "\"";
    if (!name.empty()) element += " Name=\"" + xml_escape(name) + "\"";
    if (components > 1) element += " NumberOfComponents=\"" + std::to_string(components) + "\"";
    element += " format=\"appended\" offset=\"" + std::to_string(data_.size()) + "\"/>\n";
    const std::uint64_t bytes = values.size() * sizeof(T);
    data_ += base64(reinterpret_cast<const unsigned char*>(&bytes), sizeof bytes);
    data_ += base64(reinterpret_cast<const unsigned char*>(values.data()), bytes);
    return element;
  }
  const std::string& data() const { return data_; }

 private:
  std::string data_;
};

std::vector<double> interleave(const std::array<const std::vector<double>*, 3>& c, std::size_t n) {
  std::vector<double> out(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) out[3 * i + d] = component(*c[d], i);
  }
  return out;
}

const char* host_byte_order() {
  const std::uint16_t probe = 1;
  unsigned char first;
  std::memcpy(&first, &probe, 1);
  return first == 1 ? "LittleEndian" : "BigEndian";
}

}  // namespace

void write_file_atomic(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw_errno("cannot create", tmp, errno);

  auto fail = [&](const char* what) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    throw_errno(what, path, err);
  };
  const char* data = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t written = ::write(fd, data, left);
    if (written < 0) {
      if (errno == EINTR) continue;
      fail("cannot write");
    }
    data += written;
    left -= static_cast<std::size_t>(written);
  }
  if (::fsync(fd) != 0) fail("cannot sync");
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw_errno("cannot close", path, err);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw_errno("cannot rename onto", path, err);
  }
  // Make the rename itself durable; a failure here does not make the file wrong.
  const int dir = ::open(parent_directory(path).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
}

std::string format_double(double value) {
  std::string out;
  append_double(out, value);
  return out;
}

void write_vtp(const std::string& path, const Snapshot& s) {
  if (s.dim < 1 || s.dim > 3) throw std::invalid_argument("write_vtp: dim must be 1, 2 or 3");
  const std::size_t n = s.n;
  check_optional(s.x, n, true, "x");
  check_optional(s.y, n, s.dim >= 2, "y");
  check_optional(s.z, n, s.dim >= 3, "z");
  for (const auto& [name, values] : s.scalars) check_size(values, n, name);
  for (const auto& [name, c] : s.vectors) {
    for (int d = 0; d < 3; ++d) check_optional(c[d], n, d < s.dim, name);
  }
  for (const auto& [name, c] : s.tensors) {
    for (int k = 0; k < 9; ++k) check_optional(c[k], n, false, name);
  }
  for (const auto& [name, values] : s.integers) {
    if (values.size() != n)
      throw std::invalid_argument("write_vtp: '" + name + "' has " + std::to_string(values.size()) +
                                  " values for " + std::to_string(n) + " points");
  }

  AppendedArrays appended;
  std::string point_data;
  for (const auto& [name, values] : s.scalars) {
    point_data += "        " + appended.add(values, "Float64", name, 1);
  }
  for (const auto& [name, c] : s.vectors) {
    point_data +=
        "        " + appended.add(interleave({&c[0], &c[1], &c[2]}, n), "Float64", name, 3);
  }
  for (const auto& [name, c] : s.tensors) {
    std::vector<double> flat(9 * n);
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < 9; ++k) flat[9 * i + k] = component(c[k], i);
    point_data += "        " + appended.add(flat, "Float64", name, 9);
  }
  for (const auto& [name, values] : s.integers)
    point_data += "        " + appended.add(values, "Int64", name, 1);
  const std::string points = appended.add(interleave({&s.x, &s.y, &s.z}, n), "Float64", "", 3);
  // Point i is vertex cell i: connectivity 0..n-1, offsets 1..n.
  std::vector<std::int64_t> connectivity(n), offsets(n);
  for (std::size_t i = 0; i < n; ++i) {
    connectivity[i] = static_cast<std::int64_t>(i);
    offsets[i] = static_cast<std::int64_t>(i + 1);
  }
  std::string verts = appended.add(connectivity, "Int64", "connectivity", 1);
  verts += "        " + appended.add(offsets, "Int64", "offsets", 1);

  const std::string count = std::to_string(n);
  std::string out = "<?xml version=\"1.0\"?>\n";
  out += "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"" +
         std::string(host_byte_order()) + "\" header_type=\"UInt64\">\n";
  out += "  <PolyData>\n";
  out += "    <Piece NumberOfPoints=\"" + count + "\" NumberOfVerts=\"" + count +
         "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";
  out += "      <PointData>\n" + point_data + "      </PointData>\n";
  out += "      <Points>\n        " + points + "      </Points>\n";
  out += "      <Verts>\n        " + verts + "      </Verts>\n";
  out += "    </Piece>\n  </PolyData>\n";
  out += "  <AppendedData encoding=\"base64\">\n   _" + appended.data() + "\n  </AppendedData>\n";
  out += "</VTKFile>\n";
  write_file_atomic(path, out);
}

void PvdIndex::add(double time, const std::string& file) {
  entries_.emplace_back(time, file);
}

void PvdIndex::write(const std::string& path) const {
  std::string out = "<?xml version=\"1.0\"?>\n";
  out += "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n";
  out += "  <Collection>\n";
  for (const auto& [time, file] : entries_) {
    out += "    <DataSet timestep=\"" + format_double(time) + "\" group=\"\" part=\"0\" file=\"" +
           xml_escape(file) + "\"/>\n";
  }
  out += "  </Collection>\n</VTKFile>\n";
  write_file_atomic(path, out);
}

CsvSeries::CsvSeries(std::vector<std::string> columns) : columns_(std::move(columns)) {
  if (columns_.empty()) throw std::invalid_argument("CsvSeries: no columns");
  for (const auto& c : columns_) {
    if (c.empty() || c.find_first_of(",\"\r\n") != std::string::npos) {
      throw std::invalid_argument("CsvSeries: bad column name '" + c + "'");
    }
  }
}

void CsvSeries::add_row(const std::vector<double>& row) {
  if (row.size() != columns_.size()) {
    throw std::invalid_argument("CsvSeries: row of " + std::to_string(row.size()) + " values for " +
                                std::to_string(columns_.size()) + " columns");
  }
  values_.insert(values_.end(), row.begin(), row.end());
}

std::string CsvSeries::to_csv() const {
  std::string out;
  out.reserve(24 * (values_.size() + columns_.size()));
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    if (c > 0) out += ',';
    out += columns_[c];
  }
  out += '\n';
  for (std::size_t i = 0; i < values_.size(); ++i) {
    append_double(out, values_[i]);
    out += (i + 1) % columns_.size() == 0 ? '\n' : ',';
  }
  return out;
}

void CsvSeries::write(const std::string& path) const {
  write_file_atomic(path, to_csv());
}

std::string summary_json(const RunSummary& s) {
  nlohmann::json errors = nlohmann::json::object();
  for (const auto& [key, value] : s.errors) errors[key] = value;
  nlohmann::json extra = nlohmann::json::object();
  for (const auto& [key, value] : s.extra) extra[key] = value;
  const nlohmann::json j = {
      {"steps", s.steps},
      {"wall_s", s.wall_s},
      {"real_particles", s.real_particles},
      {"virtual_particles", s.virtual_particles},
      {"backend", s.backend},
      {"threads", s.threads},
      {"particle_steps_per_s", s.particle_steps_per_s},
      {"simulated_time_s", s.simulated_time_s},
      {"dt_s", s.dt_s},
      {"scene", s.scene},
      {"status", s.status},
      {"message", s.message},
      {"errors", errors},
      {"extra", extra},
      {"warnings", s.warnings},
  };
  // Replace invalid UTF-8 (a message may quote a file) rather than throwing at the end of a run.
  return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

void write_summary_json(const std::string& path, const RunSummary& summary) {
  write_file_atomic(path, summary_json(summary));
}

std::string progress_text(long step, long total_steps, double t, double steps_per_s,
                          double energy) {
  char buf[200];
  int len = std::snprintf(buf, sizeof buf, "step %ld/%ld  t = %.2e s  %.0f steps/s", step,
                          total_steps, t, steps_per_s);
  if (steps_per_s > 0 && total_steps >= step && len > 0 && len < static_cast<int>(sizeof buf)) {
    const double eta = static_cast<double>(total_steps - step) / steps_per_s;
    len += std::snprintf(buf + len, sizeof buf - len, "  ETA %.0f s", eta);
  }
  if (std::isfinite(energy) && len > 0 && len < static_cast<int>(sizeof buf))
    std::snprintf(buf + len, sizeof buf - len, "  E = %.6e", energy);
  return buf;
}

ProgressLine::ProgressLine(long total_steps, bool enabled, double log_every_s, int terminal)
    : total_steps_(total_steps),
      enabled_(enabled),
      terminal_(terminal < 0 ? ::isatty(2) == 1 : terminal == 1),
      log_every_s_(log_every_s),
      start_(Clock::now()),
      last_print_(start_) {}

ProgressLine::~ProgressLine() {
  finish();
}

bool ProgressLine::due(long step, double t) {
  if (first_step_ < 0) {
    first_step_ = step;
    start_ = last_print_ = Clock::now();
  }
  last_step_ = step;
  last_t_ = t;
  const auto now = Clock::now();
  const auto every =
      terminal_ ? std::chrono::duration<double>(0.25) : std::chrono::duration<double>(log_every_s_);
  if (now - last_print_ < every) return false;
  last_print_ = now;
  return true;
}

void ProgressLine::print(long step, double t, double energy) {
  const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
  const double rate = elapsed > 0 ? static_cast<double>(step - first_step_) / elapsed : 0.0;
  const std::string text = progress_text(step, total_steps_, t, rate, energy);
  // On a terminal, trailing spaces blank out the rest of a longer previous line.
  if (terminal_)
    std::fprintf(stderr, "\r%s    ", text.c_str());
  else
    std::fprintf(stderr, "tsph: %s\n", text.c_str());
  std::fflush(stderr);
  printed_ = true;
}

void ProgressLine::finish_with(double energy) {
  if (!enabled_) return;
  if (first_step_ >= 0 && (terminal_ || printed_)) print(last_step_, last_t_, energy);
  if (printed_ && terminal_) std::fputc('\n', stderr);
  enabled_ = false;
}

}  // namespace tsph
