#include "tsph/checkpoint.hpp"

#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "tsph/output.hpp"

namespace tsph {

namespace {
// Layout: magic, format version, payload length, payload, CRC-32 of the payload (zlib's). The
// payload is three sections (text, reals, integers), each a count followed by (key length, key,
// element count, raw little-endian elements).
constexpr char MAGIC[8] = {'T', 'S', 'P', 'H', 'C', 'K', 'P', 'T'};
constexpr std::uint32_t VERSION = 2;

std::uint32_t crc_of(const char* p, std::size_t n) {
  uLong crc = ::crc32(0L, Z_NULL, 0);
  while (n > 0) {  // zlib takes uInt lengths
    const uInt chunk = uInt(std::min<std::size_t>(n, 1u << 30));
    crc = ::crc32(crc, reinterpret_cast<const Bytef*>(p), chunk);
    p += chunk;
    n -= chunk;
  }
  return std::uint32_t(crc);
}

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
  std::size_t end;  // the payload's end
  void need(std::size_t n) const {
    if (end - pos < n)
      throw CheckpointError(path + ": damaged checkpoint: a field at byte " + std::to_string(pos) +
                            " runs past the end of the payload");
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
  if (it == reals.end()) throw CheckpointError("checkpoint has no array '" + key + "'");
  return it->second;
}
const std::vector<std::int64_t>& Checkpoint::integer(const std::string& key) const {
  auto it = integers.find(key);
  if (it == integers.end()) throw CheckpointError("checkpoint has no array '" + key + "'");
  return it->second;
}
const std::string& Checkpoint::string(const std::string& key) const {
  auto it = text.find(key);
  if (it == text.end()) throw CheckpointError("checkpoint has no entry '" + key + "'");
  return it->second;
}

std::string serialise_checkpoint(const Checkpoint& c) {
  std::string body;
  put(body, std::uint64_t(c.text.size()));
  for (const auto& [k, v] : c.text) {
    put(body, std::uint64_t(k.size()));
    put_bytes(body, k.data(), k.size());
    put(body, std::uint64_t(v.size()));
    put_bytes(body, v.data(), v.size());
  }
  put(body, std::uint64_t(c.reals.size()));
  for (const auto& [k, v] : c.reals) {
    put(body, std::uint64_t(k.size()));
    put_bytes(body, k.data(), k.size());
    put(body, std::uint64_t(v.size()));
    put_bytes(body, v.data(), v.size() * sizeof(double));
  }
  put(body, std::uint64_t(c.integers.size()));
  for (const auto& [k, v] : c.integers) {
    put(body, std::uint64_t(k.size()));
    put_bytes(body, k.data(), k.size());
    put(body, std::uint64_t(v.size()));
    put_bytes(body, v.data(), v.size() * sizeof(std::int64_t));
  }
  std::string out;
  put_bytes(out, MAGIC, sizeof MAGIC);
  put(out, VERSION);
  put(out, std::uint64_t(body.size()));
  out += body;
  put(out, crc_of(body.data(), body.size()));
  return out;
}

void write_checkpoint(const std::string& path, const Checkpoint& c) {
  write_file_atomic(path, serialise_checkpoint(c));
}

Checkpoint parse_checkpoint(const std::string& data, const std::string& path) {
  constexpr std::size_t HEAD = sizeof MAGIC + sizeof(std::uint32_t) + sizeof(std::uint64_t);
  if (data.size() < HEAD + sizeof(std::uint32_t) ||
      data.compare(0, sizeof MAGIC, MAGIC, sizeof MAGIC) != 0)
    throw CheckpointError(path + ": not a tsph checkpoint");
  std::uint32_t version;
  std::uint64_t length;
  std::memcpy(&version, data.data() + sizeof MAGIC, sizeof version);
  std::memcpy(&length, data.data() + sizeof MAGIC + sizeof version, sizeof length);
  if (version != VERSION)
    throw CheckpointError(path + ": checkpoint format version " + std::to_string(version) +
                          ", this tsph reads version " + std::to_string(VERSION));
  if (length != data.size() - HEAD - sizeof(std::uint32_t))
    throw CheckpointError(path + ": damaged checkpoint: the header gives a payload of " +
                          std::to_string(length) + " bytes, the file holds " +
                          std::to_string(data.size() - HEAD - sizeof(std::uint32_t)) +
                          " (truncated or appended to)");
  std::uint32_t stored;
  std::memcpy(&stored, data.data() + HEAD + length, sizeof stored);
  if (stored != crc_of(data.data() + HEAD, length))
    throw CheckpointError(path +
                          ": damaged checkpoint: its CRC-32 checksum does not match "
                          "its contents");
  Reader r{data, path, HEAD, HEAD + length};
  // Counts are bounded by the bytes left, so a damaged count cannot ask for terabytes.
  auto count = [&](std::size_t element) {
    const auto m = r.get<std::uint64_t>();
    if (m > (r.end - r.pos) / element)
      throw CheckpointError(path + ": damaged checkpoint: a count of " + std::to_string(m) +
                            " at byte " + std::to_string(r.pos - 8) + " exceeds the bytes left");
    return std::size_t(m);
  };
  // The writer's sections are std::maps: keys strictly ascending, so a repeated key is damage.
  std::string previous;
  auto key = [&](std::size_t index) {
    std::string k = r.bytes(count(1));
    if (index > 0 && !(previous < k))
      throw CheckpointError(path + ": damaged checkpoint: key '" + k.substr(0, 80) +
                            "' repeated or out of order");
    previous = k;
    return k;
  };
  Checkpoint c;
  for (std::size_t n = count(16), i = 0; i < n; ++i) {
    std::string k = key(i);
    c.text[k] = r.bytes(count(1));
  }
  for (std::size_t n = count(16), i = 0; i < n; ++i) {
    std::string k = key(i);
    const auto m = count(sizeof(double));
    std::vector<double> v(m);
    if (m > 0) std::memcpy(v.data(), r.bytes(m * sizeof(double)).data(), m * sizeof(double));
    c.reals[k] = std::move(v);
  }
  for (std::size_t n = count(16), i = 0; i < n; ++i) {
    std::string k = key(i);
    const auto m = count(sizeof(std::int64_t));
    std::vector<std::int64_t> v(m);
    if (m > 0)
      std::memcpy(v.data(), r.bytes(m * sizeof(std::int64_t)).data(), m * sizeof(std::int64_t));
    c.integers[k] = std::move(v);
  }
  if (r.pos != r.end) throw CheckpointError(path + ": damaged checkpoint: trailing bytes");
  return c;
}

Checkpoint read_checkpoint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CheckpointError(path + ": no checkpoint (run with --checkpoint-every N)");
  const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse_checkpoint(data, path);
}

std::string checkpoint_path(const std::string& out_dir) { return out_dir + "/checkpoint.bin"; }

}  // namespace tsph
