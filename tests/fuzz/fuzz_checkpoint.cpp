// libFuzzer target for the checkpoint reader (engine/src/checkpoint.cpp).
//
// Input: a first byte, then bytes. With the first byte's low bit clear the bytes are a whole
// checkpoint file, as read from disk (the checksum then stops nearly everything). With it set
// they are a payload, wrapped in a correct header and CRC-32, so the fuzzer reaches the
// section, count and length checks behind the checksum.
//
// The contract under test: a damaged file throws tsph::CheckpointError, nothing else, and never
// asks for more memory than the file has bytes. Any other exception, a crash, a hang or a
// sanitizer report is a bug. A file that is accepted must serialise back to the same bytes.
#include <zlib.h>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "tsph/checkpoint.hpp"

namespace {

[[noreturn]] void bug(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_checkpoint: %s: %s\n", what, detail.c_str());
  std::abort();
}

std::string wrap(const std::string& payload) {
  std::string out("TSPHCKPT", 8);
  const std::uint32_t version = 2;
  const std::uint64_t length = payload.size();
  out.append(reinterpret_cast<const char*>(&version), sizeof version);
  out.append(reinterpret_cast<const char*>(&length), sizeof length);
  out += payload;
  const auto crc = std::uint32_t(
      ::crc32(0L, reinterpret_cast<const Bytef*>(payload.data()), uInt(payload.size())));
  out.append(reinterpret_cast<const char*>(&crc), sizeof crc);
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string rest(reinterpret_cast<const char*>(data) + 1, size - 1);
  const std::string file = (data[0] & 1) ? wrap(rest) : rest;
  try {
    const tsph::Checkpoint c = tsph::parse_checkpoint(file, "fuzz.bin");
    if (tsph::serialise_checkpoint(c) != file) bug("accepted file does not round-trip", "");
  } catch (const tsph::CheckpointError& e) {
    if (std::string(e.what()).empty()) bug("CheckpointError without a message", "");
  } catch (const std::exception& e) {
    bug("exception other than CheckpointError escaped", e.what());
  } catch (...) {
    bug("non-std exception escaped", "");
  }
  return 0;
}
