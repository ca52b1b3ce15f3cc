// libFuzzer target for the scene parser and validator (engine/src/scene.cpp, engine/src/scene/).
//
// Input: the bytes of a scene file, optionally followed by a NUL byte and `--set` overrides, one
// per line ("time.courant=0.5\nparticles.count=[401]"). The whole input (NULs included) is also
// parsed as a scene on its own, so binary garbage reaches the TOML reader too.
//
// The contract under test: a bad scene throws tsph::SceneError, nothing else. Any other exception,
// a crash, a hang or a sanitizer report is a bug. A scene that is accepted must have finite,
// positive derived quantities (spacing, wave speed), since the run loop divides by them.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "tsph/scene.hpp"

namespace {

[[noreturn]] void bug(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_scene: %s: %s\n", what, detail.c_str());
  std::abort();
}

void check_accepted(const tsph::Scene& s) {
  const double dx = s.spacing(), c = s.material.wave_speed();
  if (!(std::isfinite(dx) && dx > 0)) bug("accepted scene has a bad spacing", std::to_string(dx));
  if (!(std::isfinite(c) && c > 0)) bug("accepted scene has a bad wave speed", std::to_string(c));
  // Time functions and initial fields are evaluated by the run; they must not trap here.
  volatile double sink = 0;
  for (const auto& b : s.boundaries)
    for (const auto& [comp, f] : b.prescribed) sink = sink + f(0.0) + f(s.time.end);
  for (const auto& f : s.initial) sink = sink + f(s.particles.origin[0], s.particles.origin[1]);
  (void)sink;
}

void parse(const std::string& text, const std::vector<std::string>& overrides) {
  try {
    check_accepted(tsph::parse_scene(text, "fuzz.toml", overrides));
  } catch (const tsph::SceneError& e) {
    // The message must at least name where the error is.
    if (std::string(e.what()).empty()) bug("SceneError without a message", "");
  } catch (const std::exception& e) {
    bug("exception other than SceneError escaped", e.what());
  } catch (...) {
    bug("non-std exception escaped", "");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string all(reinterpret_cast<const char*>(data), size);
  parse(all, {});
  const auto nul = all.find('\0');
  if (nul == std::string::npos) return 0;
  std::vector<std::string> overrides;
  for (std::size_t begin = nul + 1; begin <= all.size() && overrides.size() < 8;) {
    const auto end = all.find('\n', begin);
    overrides.push_back(all.substr(begin, end == std::string::npos ? std::string::npos : end - begin));
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  parse(all.substr(0, nul), overrides);
  return 0;
}
