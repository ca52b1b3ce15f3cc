#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "tsph/analytic.hpp"
#include "tsph/output.hpp"

namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A fresh directory per test, removed afterwards.
class OutputFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "tsph_output_XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::size_t entries() const {
    return std::distance(fs::directory_iterator(dir_), fs::directory_iterator{});
  }
  fs::path dir_;
};

TEST_F(OutputFiles, AtomicWriteReplacesContentAndLeavesNoTemporary) {
  const std::string path = (dir_ / "a.txt").string();
  tsph::write_file_atomic(path, "first version, longer than the second\n");
  tsph::write_file_atomic(path, "second\n");
  EXPECT_EQ(read_text(path), "second\n");
  EXPECT_EQ(entries(), 1u);
}

TEST_F(OutputFiles, FailedWriteThrowsNamingThePathAndLeavesNothing) {
  const std::string path = (dir_ / "missing" / "a.txt").string();
  try {
    tsph::write_file_atomic(path, "x");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(std::strerror(ENOENT)), std::string::npos) << e.what();
  }
  EXPECT_EQ(entries(), 0u);
}

TEST_F(OutputFiles, FailedRenameRemovesTheTemporary) {
  // The target is a non-empty directory: the temporary is written, the rename fails.
  fs::create_directories(dir_ / "target" / "child");
  EXPECT_THROW(tsph::write_file_atomic((dir_ / "target").string(), "x"), std::runtime_error);
  EXPECT_EQ(entries(), 1u);
  EXPECT_TRUE(fs::is_directory(dir_ / "target"));
}

TEST(Output, FormatDoubleRoundTripsBitExactly) {
  for (const double v :
       {0.1, 1.0 / 3.0, -2.5e-300, 4.9e-324, 1.7976931348623157e308, -0.0, 123456789.123456789}) {
    const std::string s = tsph::format_double(v);
    const double back = std::strtod(s.c_str(), nullptr);
    EXPECT_EQ(std::memcmp(&back, &v, sizeof v), 0) << s;
  }
  EXPECT_EQ(tsph::format_double(0.5), "0.5");
}

TEST_F(OutputFiles, CsvRoundTrip) {
  tsph::CsvSeries csv({"t_s", "stress_Pa", "energy_J"});
  const std::vector<std::vector<double>> rows = {
      {0.0, -4e6, 1.0 / 3.0}, {5e-5, -7.999999999999999e6, 2.0 / 7.0}, {1e-4, 1e-310, -0.1}};
  for (const auto& r : rows) csv.add_row(r);
  EXPECT_EQ(csv.rows(), 3u);
  EXPECT_THROW(csv.add_row({1.0, 2.0}), std::invalid_argument);
  EXPECT_EQ(csv.rows(), 3u);

  const fs::path path = dir_ / "series.csv";
  csv.write(path.string());
  std::istringstream in(read_text(path));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t_s,stress_Pa,energy_J");
  for (const auto& r : rows) {
    ASSERT_TRUE(std::getline(in, line));
    std::istringstream fields(line);
    std::string field;
    for (const double expected : r) {
      ASSERT_TRUE(std::getline(fields, field, ','));
      const double value = std::strtod(field.c_str(), nullptr);
      EXPECT_EQ(std::memcmp(&value, &expected, sizeof value), 0) << field;
    }
    EXPECT_FALSE(std::getline(fields, field, ','));
  }
  EXPECT_FALSE(std::getline(in, line));
}

TEST(Output, CsvRejectsBadColumns) {
  EXPECT_THROW(tsph::CsvSeries({}), std::invalid_argument);
  EXPECT_THROW(tsph::CsvSeries({"a,b"}), std::invalid_argument);
}

TEST_F(OutputFiles, SummaryJsonHasTheRequiredKeys) {
  tsph::RunSummary s;
  s.steps = 400;
  s.wall_s = 1.5;
  s.real_particles = 101;
  s.virtual_particles = 100;
  s.backend = "OpenMP";
  s.threads = 2;
  s.particle_steps_per_s = 8.04e4;
  s.simulated_time_s = 0.02;
  s.dt_s = 5e-5;
  s.scene = "cases/shock_bar.toml";
  s.status = "ok";
  s.message = "done";
  s.errors = {{"stress_L", 10.0}, {"stress_L_masked", 1e-13}};
  s.extra = {{"energy_J_m2", 1e5}, {"diverged", std::numeric_limits<double>::quiet_NaN()}};
  s.warnings = {"courant above 1"};
  const fs::path path = dir_ / "summary.json";
  tsph::write_summary_json(path.string(), s);

  const auto j = nlohmann::json::parse(read_text(path));
  for (const char* key : {"steps", "wall_s", "real_particles", "virtual_particles", "backend",
                          "threads", "particle_steps_per_s", "simulated_time_s", "dt_s", "scene",
                          "status", "message", "errors", "extra", "warnings"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["steps"], 400);
  EXPECT_EQ(j["real_particles"], 101);
  EXPECT_EQ(j["backend"], "OpenMP");
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["dt_s"].get<double>(), 5e-5);
  EXPECT_TRUE(j["errors"].is_object());
  EXPECT_EQ(j["errors"]["stress_L_masked"].get<double>(), 1e-13);
  EXPECT_EQ(j["extra"]["energy_J_m2"].get<double>(), 1e5);
  EXPECT_TRUE(j["extra"]["diverged"].is_null());  // JSON has no NaN
  EXPECT_EQ(j["warnings"], nlohmann::json::array({"courant above 1"}));
}

TEST_F(OutputFiles, VtpRejectsInconsistentSizes) {
  tsph::Snapshot s;
  s.dim = 2;
  s.n = 3;
  s.x = {0, 1, 2};
  s.y = {0, 1};
  EXPECT_THROW(tsph::write_vtp((dir_ / "a.vtp").string(), s), std::invalid_argument);
  s.y = {0, 1, 2};
  s.scalars = {{"p", {1, 2}}};
  EXPECT_THROW(tsph::write_vtp((dir_ / "a.vtp").string(), s), std::invalid_argument);
  EXPECT_EQ(entries(), 0u);
}

TEST_F(OutputFiles, VtpWithoutParticlesIsWritten) {
  tsph::Snapshot s;
  s.dim = 1;
  tsph::write_vtp((dir_ / "empty.vtp").string(), s);
  EXPECT_NE(read_text(dir_ / "empty.vtp").find("NumberOfPoints=\"0\""), std::string::npos);
}

TEST(Output, ProgressTextFormat) {
  EXPECT_EQ(tsph::progress_text(1234, 5000, 1.23e-2, 5678.0),
            "step 1234/5000  t = 1.23e-02 s  5678 steps/s  ETA 1 s");
  EXPECT_EQ(tsph::progress_text(0, 10, 0.0, 0.0), "step 0/10  t = 0.00e+00 s  0 steps/s");
}

TEST(Output, ProgressTextWithEnergy) {
  EXPECT_EQ(tsph::progress_text(10, 20, 1e-3, 100.0, 1.5),
            "step 10/20  t = 1.00e-03 s  100 steps/s  ETA 0 s  E = 1.500000e+00");
}

TEST(Output, ProgressInALogIsFullLines) {
  // Not a terminal: a full line per interval (0 here: every update), no carriage return, the
  // energy asked for only when a line is printed, and a last line at the end.
  int asked = 0;
  const auto energy = [&] { return double(++asked); };
  ::testing::internal::CaptureStderr();
  {
    tsph::ProgressLine log(100, true, 0.0, 0);
    log.update(1, 0.1, energy);
    log.update(2, 0.2, energy);
    log.finish(energy);
  }
  const std::string out = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(out.find('\r'), std::string::npos) << out;
  EXPECT_NE(out.find("tsph: step 2/100  t = 2.00e-01 s"), std::string::npos) << out;
  EXPECT_NE(out.find("E = 3.000000e+00\n"), std::string::npos) << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 3) << out;
  EXPECT_EQ(asked, 3);
  // A run shorter than the interval writes nothing and computes no energy.
  asked = 0;
  ::testing::internal::CaptureStderr();
  {
    tsph::ProgressLine quiet(100, true, 3600.0, 0);
    quiet.update(1, 0.1, energy);
    quiet.finish(energy);
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(asked, 0);
}

TEST(Output, ProgressLineIsQuietWhenDisabled) {
  tsph::ProgressLine off(10, false);
  EXPECT_FALSE(off.active());
  off.update(1, 0.1);
  off.finish();
}

// --- analytic solutions, docs/method.md §9 -------------------------------------------------------

// The paper's shock bar: E = 80 MPa, ρ = 2000, so c = 200 m/s and σ0 = ρ c v0 = 4 MPa.
const tsph::ShockBar paper_bar{1.0, 200.0, 10.0, 2.5e-3, 2000.0};

TEST(Analytic, ShockBarStressAtTheFixedEnd) {
  const double L = paper_bar.L;
  EXPECT_EQ(paper_bar.stress(L, 0.0), 0.0);
  EXPECT_EQ(paper_bar.stress(L, 4.99e-3), 0.0);
  EXPECT_EQ(paper_bar.stress(L, 5.0e-3), -8e6);  // χ is closed on the left
  EXPECT_EQ(paper_bar.stress(L, 6.0e-3), -8e6);
  EXPECT_EQ(paper_bar.stress(L, 7.49e-3), -8e6);
  EXPECT_EQ(paper_bar.stress(L, 7.51e-3), 0.0);
  EXPECT_EQ(paper_bar.stress(L, 12.0e-3), 0.0);
  EXPECT_EQ(paper_bar.stress(L, 14.99e-3), 0.0);
  EXPECT_EQ(paper_bar.stress(L, 16.0e-3), -8e6);  // k = 1
  EXPECT_EQ(paper_bar.stress(L, 18.0e-3), 0.0);
  EXPECT_EQ(paper_bar.velocity(L, 6.0e-3), 0.0);
}

TEST(Analytic, ShockBarAtMidBar) {
  const double x = 0.5;  // incident wave at 2.5 ms, reflection at 7.5 ms
  EXPECT_EQ(paper_bar.stress(x, 2.0e-3), 0.0);
  EXPECT_EQ(paper_bar.stress(x, 3.0e-3), -4e6);
  EXPECT_EQ(paper_bar.velocity(x, 3.0e-3), 10.0);
  EXPECT_EQ(paper_bar.stress(x, 6.0e-3), 0.0);
  EXPECT_EQ(paper_bar.stress(x, 8.0e-3), -4e6);
  EXPECT_EQ(paper_bar.velocity(x, 8.0e-3), -10.0);
  EXPECT_EQ(paper_bar.stress(x, 13.0e-3), -4e6);  // k = 1 incident again (driven end reflects)
  EXPECT_EQ(paper_bar.velocity(x, 13.0e-3), 10.0);
  // Tension mirror: v0 → −v0 gives exactly −σ.
  const tsph::ShockBar tension{1.0, 200.0, -10.0, 2.5e-3, 2000.0};
  EXPECT_EQ(tension.stress(x, 3.0e-3), 4e6);
}

TEST(Analytic, ShockBarJumpTimes) {
  const auto mid = paper_bar.jump_times(0.5, 19e-3);
  const std::vector<double> expected_mid = {2.5e-3, 5e-3, 7.5e-3, 10e-3, 12.5e-3, 15e-3, 17.5e-3};
  ASSERT_EQ(mid.size(), expected_mid.size());
  for (std::size_t i = 0; i < mid.size(); ++i) EXPECT_NEAR(mid[i], expected_mid[i], 1e-15);
  // At x = L the incident and reflected arrivals coincide: listed once.
  const auto end = paper_bar.jump_times(1.0, 20e-3);
  ASSERT_EQ(end.size(), 4u);
  EXPECT_NEAR(end[0], 5e-3, 1e-15);
  EXPECT_NEAR(end[1], 7.5e-3, 1e-15);
  EXPECT_NEAR(end[2], 15e-3, 1e-15);
  EXPECT_NEAR(end[3], 17.5e-3, 1e-15);
}

TEST(Analytic, ShockBarEnergyInput) {
  // ∫ −σ(0,t) v(0,t) dt = σ0 v0 · duration = ρ c v0² · duration = 1e5 J/m².
  EXPECT_DOUBLE_EQ(paper_bar.energy_input(), 1e5);
  EXPECT_DOUBLE_EQ(paper_bar.energy_input(1.25e-3), 0.5e5);
  EXPECT_DOUBLE_EQ(paper_bar.energy_input(20e-3), 1e5);  // then constant
  EXPECT_EQ(paper_bar.energy_input(0.0), 0.0);
  // A pulse longer than T = 10 ms: from T on the reflection off the driven end triples the
  // stress there, so the work is σ0 v0 (15 ms + 2 · 5 ms).
  const tsph::ShockBar long_pulse{1.0, 200.0, 10.0, 15e-3, 2000.0};
  EXPECT_DOUBLE_EQ(long_pulse.stress(0.0, 12e-3), -12e6);
  EXPECT_DOUBLE_EQ(long_pulse.energy_input(), 4e6 * 10.0 * 25e-3);
}

TEST(Analytic, VibratingBar) {
  // The paper's case: E = 50, ρ = 25, c = √2, v0 = 0.1.
  const double c = std::sqrt(2.0);
  const tsph::VibratingBar bar{1.0, c, 50.0, 0.1};
  const double pi = std::acos(-1.0);
  const double t_quarter = 1.0 / (2 * c);  // sin(πct/L) = 1
  EXPECT_NEAR(bar.displacement(0.5, t_quarter), 0.1 / (pi * c), 1e-15);
  EXPECT_NEAR(bar.stress(0.0, t_quarter), 50 * 0.1 / c, 1e-13);
  EXPECT_NEAR(bar.stress(1.0, t_quarter), -50 * 0.1 / c, 1e-13);
  EXPECT_NEAR(bar.stress(0.5, t_quarter), 0.0, 1e-13);
  EXPECT_NEAR(bar.velocity(0.25, 0.0), 0.1 * std::sin(pi / 4), 1e-15);
  EXPECT_NEAR(bar.velocity(0.5, t_quarter), 0.0, 1e-15);
  EXPECT_EQ(bar.displacement(0.3, 0.0), 0.0);
  // v = ∂u/∂t, by a central difference.
  const double t = 0.2, h = 1e-6;
  EXPECT_NEAR((bar.displacement(0.3, t + h) - bar.displacement(0.3, t - h)) / (2 * h),
              bar.velocity(0.3, t), 1e-9);
}

TEST(Analytic, RelativeL2) {
  EXPECT_DOUBLE_EQ(tsph::relative_l2_percent({3, 4}, {3, 4}), 0.0);
  // √((1 + 4)/(9 + 16)) = √0.2
  EXPECT_DOUBLE_EQ(tsph::relative_l2_percent({4, 6}, {3, 4}), 100 * std::sqrt(0.2));
  EXPECT_DOUBLE_EQ(tsph::relative_l2_percent({0, 0}, {0, 0}), 0.0);
  EXPECT_TRUE(std::isinf(tsph::relative_l2_percent({1, 0}, {0, 0})));
  EXPECT_TRUE(std::isnan(tsph::relative_l2_percent({}, {})));
  EXPECT_THROW(tsph::relative_l2_percent({1}, {1, 2}), std::invalid_argument);
}

TEST(Analytic, MaskedRelativeL2DropsSamplesNearJumps) {
  const std::vector<double> times = {0.0, 1.0, 2.0, 3.0, 4.0};
  const std::vector<double> exact = {1, 1, 1, 1, 1};
  const std::vector<double> numeric = {1, 1, 5, 1, 2};  // wrong at t = 2 (a jump) and t = 4
  // Only t = 2 is within ±0.3 of a jump (at 2.2 and at 10, unsorted on purpose).
  EXPECT_DOUBLE_EQ(tsph::masked_relative_l2_percent(times, numeric, exact, {10.0, 2.2}, 0.3),
                   100 * std::sqrt(1.0 / 4.0));
  // Too narrow a mask keeps everything: the unmasked norm.
  EXPECT_DOUBLE_EQ(tsph::masked_relative_l2_percent(times, numeric, exact, {2.5}, 0.4),
                   tsph::relative_l2_percent(numeric, exact));
  // ±1.4 around 2.5 drops t = 2, 3: left with t = 0, 1 and 4.
  EXPECT_DOUBLE_EQ(tsph::masked_relative_l2_percent(times, numeric, exact, {2.5}, 1.4),
                   100 * std::sqrt(1.0 / 3.0));
  // The boundary of the mask is closed: |t − t_jump| = halfwidth is dropped.
  EXPECT_DOUBLE_EQ(tsph::masked_relative_l2_percent(times, numeric, exact, {3.0}, 1.0), 0.0);
  EXPECT_THROW(tsph::masked_relative_l2_percent({0.0}, {1, 2}, {1, 2}, {}, 0.1),
               std::invalid_argument);
}

TEST(Analytic, ExactSchemeScoresZeroMaskedOnTheShockBar) {
  // Samples of the exact solution shifted by one step at the jumps behave like a perfect scheme:
  // the unmasked norm is large, the masked one is zero.
  const double dt = 5e-5, x = 1.0;
  std::vector<double> times, exact, late;
  for (int i = 0; i <= 400; ++i) {
    const double t = i * dt;
    times.push_back(t);
    exact.push_back(paper_bar.stress(x, t));
    late.push_back(paper_bar.stress(x, t - dt));
  }
  const auto jumps = paper_bar.jump_times(x, 20e-3);
  EXPECT_GT(tsph::relative_l2_percent(late, exact), 5.0);
  EXPECT_EQ(tsph::masked_relative_l2_percent(times, late, exact, jumps, 1.01 * dt), 0.0);
}

}  // namespace
