#include "tsph/checkpoint.hpp"

#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "tsph/output.hpp"

namespace tsph {

namespace {
// Layout: magic, format version, then three sections (text, reals, integers), each a count
// followed by (key length, key, element count, raw little-endian elements).
constexpr char MAGIC[8] = {'T', 'S', 'P', 'H', 'C', 'K', 'P', 'T'};
constexpr std::uint32_t VERSION = 1;

template <class T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}
void put_bytes(std::string& out, const void* p, std::size_t n) {
  if (n > 0) out.append(static_cast<const char*>(p), n);  // an empty vector's data() may be null
}

struct Reader {
  const std::string& data;
  const std::string& path;
  std::size_t pos = 0;
  void need(std::size_t n) const {
    if (data.size() - pos < n)
      throw std::runtime_error(path + ": checkpoint truncated at byte " + std::to_string(pos));
  }
  template <class T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, data.data() + pos, sizeof v);
    pos += sizeof v;
    return v;
  }
  std::string bytes(std::size_t n) {
    need(n);
    std::string s = data.substr(pos, n);
    pos += n;
    return s;
  }
};
}  // namespace

const std::vector<double>& Checkpoint::real(const std::string& key) const {
  auto it = reals.find(key);
  if (it == reals.end()) throw std::runtime_error("checkpoint has no array '" + key + "'");
  return it->second;
}
const std::vector<std::int64_t>& Checkpoint::integer(const std::string& key) const {
  auto it = integers.find(key);
  if (it == integers.end()) throw std::runtime_error("checkpoint has no array '" + key + "'");
  return it->second;
}
const std::string& Checkpoint::string(const std::string& key) const {
  auto it = text.find(key);
  if (it == text.end()) throw std::runtime_error("checkpoint has no entry '" + key + "'");
  return it->second;
}

void write_checkpoint(const std::string& path, const Checkpoint& c) {
  std::string out;
  put_bytes(out, MAGIC, sizeof MAGIC);
  put(out, VERSION);
  put(out, std::uint64_t(c.text.size()));
  for (const auto& [k, v] : c.text) {
    put(out, std::uint64_t(k.size()));
    put_bytes(out, k.data(), k.size());
    put(out, std::uint64_t(v.size()));
    put_bytes(out, v.data(), v.size());
  }
  put(out, std::uint64_t(c.reals.size()));
  for (const auto& [k, v] : c.reals) {
    put(out, std::uint64_t(k.size()));
    put_bytes(out, k.data(), k.size());
    put(out, std::uint64_t(v.size()));
    put_bytes(out, v.data(), v.size() * sizeof(double));
  }
  put(out, std::uint64_t(c.integers.size()));
  for (const auto& [k, v] : c.integers) {
    put(out, std::uint64_t(k.size()));
    put_bytes(out, k.data(), k.size());
    put(out, std::uint64_t(v.size()));
    put_bytes(out, v.data(), v.size() * sizeof(std::int64_t));
  }
  write_file_atomic(path, out);
}

Checkpoint read_checkpoint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": no checkpoint (run with --checkpoint-every N)");
  const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Reader r{data, path};
  if (r.bytes(sizeof MAGIC) != std::string(MAGIC, sizeof MAGIC))
    throw std::runtime_error(path + ": not a tsph checkpoint");
  if (r.get<std::uint32_t>() != VERSION)
    throw std::runtime_error(path + ": checkpoint format version not supported");
  Checkpoint c;
  for (auto n = r.get<std::uint64_t>(); n > 0; --n) {
    std::string k = r.bytes(r.get<std::uint64_t>());
    c.text[k] = r.bytes(r.get<std::uint64_t>());
  }
  for (auto n = r.get<std::uint64_t>(); n > 0; --n) {
    std::string k = r.bytes(r.get<std::uint64_t>());
    const auto m = r.get<std::uint64_t>();
    if (m > data.size() / sizeof(double)) throw std::runtime_error(path + ": corrupt array " + k);
    const std::string raw = r.bytes(m * sizeof(double));
    std::vector<double> v(m);
    if (m > 0) std::memcpy(v.data(), raw.data(), raw.size());
    c.reals[k] = std::move(v);
  }
  for (auto n = r.get<std::uint64_t>(); n > 0; --n) {
    std::string k = r.bytes(r.get<std::uint64_t>());
    const auto m = r.get<std::uint64_t>();
    if (m > data.size() / sizeof(std::int64_t)) throw std::runtime_error(path + ": corrupt array " + k);
    const std::string raw = r.bytes(m * sizeof(std::int64_t));
    std::vector<std::int64_t> v(m);
    if (m > 0) std::memcpy(v.data(), raw.data(), raw.size());
    c.integers[k] = std::move(v);
  }
  if (r.pos != data.size()) throw std::runtime_error(path + ": trailing bytes in checkpoint");
  return c;
}

std::string checkpoint_path(const std::string& out_dir) { return out_dir + "/checkpoint.bin"; }

}  // namespace tsph
