#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <unistd.h>

#include "sim/sensors/analytic_trajectory.hpp"
#include "sim/sensors/stream.hpp"

using namespace otsimu;
using namespace otsimu::sensors;

namespace {

const TruthTrajectory& ten_seconds() {
  static const TruthTrajectory traj =
      make_axis_rotation(AxisRotationScene{}, sine_profile(10.0 * kRadPerDeg, 5.0), 10.0);
  return traj;
}

SensorSuiteParams suite() {
  SensorSuiteParams p;
  p.ots.occlusion.windows = {{4.0, 6.0}};
  return p;
}

std::filesystem::path temp_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("otsimu_sensors_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(const Vec3& a, const Vec3& b) {
  return same_bits(a.x(), b.x()) && same_bits(a.y(), b.y()) && same_bits(a.z(), b.z());
}
bool same_bits(const Quat& a, const Quat& b) {
  return same_bits(a.w(), b.w()) && same_bits(a.x(), b.x()) && same_bits(a.y(), b.y()) && same_bits(a.z(), b.z());
}

}  // namespace

TEST_CASE("Same seed gives a bit-identical stream, other seeds or runs differ", "[stream]") {
  const SensorRun a = simulate_sensors(ten_seconds(), suite(), 42, 0);
  const SensorRun b = simulate_sensors(ten_seconds(), suite(), 42, 0);
  CHECK(format_imu_csv(a.stream.imu) == format_imu_csv(b.stream.imu));
  CHECK(format_ots_csv(a.stream.ots, a.stream.ots_reason) == format_ots_csv(b.stream.ots, b.stream.ots_reason));
  const SensorRun c = simulate_sensors(ten_seconds(), suite(), 43, 0);
  const SensorRun d = simulate_sensors(ten_seconds(), suite(), 42, 1);
  CHECK(format_imu_csv(a.stream.imu) != format_imu_csv(c.stream.imu));
  CHECK(format_imu_csv(a.stream.imu) != format_imu_csv(d.stream.imu));
  CHECK(format_ots_csv(a.stream.ots) != format_ots_csv(d.stream.ots));
  CHECK(a.imu2_turn_on.gyro_bias != d.imu2_turn_on.gyro_bias);

  // Shape: 1000 readings per IMU (0.01 ... 10 s), 201 OTS frames (0 ... 10 s), 40 of them in
  // the [4, 6) window.
  CHECK(a.stream.imu.size() == 2000);
  CHECK(a.stream.ots.size() == 201);
  CHECK(a.stream.ots_reason.size() == 201);
  CHECK(std::count(a.stream.ots_reason.begin(), a.stream.ots_reason.end(), OtsHidden::scheduled) == 40);
  CHECK(a.imu2_bias.size() == 1000);
}

TEST_CASE("A stream's numbers do not depend on the other streams or on occlusion", "[stream]") {
  const SensorRun base = simulate_sensors(ten_seconds(), suite(), 7, 3);

  // Changing IMU1 and the OTS leaves IMU2 untouched, bit for bit.
  SensorSuiteParams other = suite();
  other.imu1.gyroscope_noise_density *= 3.0;
  other.imu1.gyro.turn_on_bias_sigma *= 2.0;
  other.ots.mode = OtsNoiseMode::pose;
  const SensorRun changed = simulate_sensors(ten_seconds(), other, 7, 3);
  std::size_t compared = 0;
  for (std::size_t i = 0; i < base.stream.imu.size(); ++i) {
    if (base.stream.imu[i].imu != ImuId::I2) continue;
    REQUIRE(changed.stream.imu[i].imu == ImuId::I2);
    REQUIRE(same_bits(base.stream.imu[i].gyro_rad_s, changed.stream.imu[i].gyro_rad_s));
    REQUIRE(same_bits(base.stream.imu[i].accel_m_s2, changed.stream.imu[i].accel_m_s2));
    ++compared;
  }
  CHECK(compared == 1000);

  // Drop-outs on and windows off: every frame visible in both runs has the same noisy pose.
  SensorSuiteParams drops = suite();
  drops.ots.occlusion.windows.clear();
  drops.ots.occlusion.dropout.frame_probability = 0.3;
  const SensorRun dropped = simulate_sensors(ten_seconds(), drops, 7, 3);
  int both = 0, differ = 0;
  for (std::size_t k = 0; k < base.stream.ots.size(); ++k) {
    const OtsSample& x = base.stream.ots[k];
    const OtsSample& y = dropped.stream.ots[k];
    REQUIRE(x.t_ns == y.t_ns);
    if (x.visible != y.visible) ++differ;
    if (!(x.visible && y.visible)) continue;
    REQUIRE(same_bits(x.q_OM, y.q_OM));
    REQUIRE(same_bits(x.p_OM_O, y.p_OM_O));
    ++both;
  }
  CHECK(both > 80);
  CHECK(differ > 40);
}

TEST_CASE("IMU merge and arrival order", "[stream]") {
  const SensorRun run = simulate_sensors(ten_seconds(), suite(), 1, 0);
  const auto& imu = run.stream.imu;
  for (std::size_t i = 1; i < imu.size(); ++i) {
    REQUIRE(imu[i - 1].t_ns <= imu[i].t_ns);
    if (imu[i - 1].t_ns == imu[i].t_ns) REQUIRE((imu[i - 1].imu == ImuId::I1 && imu[i].imu == ImuId::I2));
  }
  const auto ev = arrival_order(run.stream);
  REQUIRE(ev.size() == imu.size() + run.stream.ots.size());
  for (std::size_t i = 1; i < ev.size(); ++i) {
    REQUIRE(ev[i - 1].arrival_ns <= ev[i].arrival_ns);
    if (ev[i - 1].arrival_ns == ev[i].arrival_ns) REQUIRE(!(ev[i - 1].kind == StreamEvent::Kind::ots && ev[i].kind == StreamEvent::Kind::imu));
  }
  // A frame exposed at t arrives ~30 ms later: the first OTS event comes after the IMU readings
  // up to 0.03 s (6 of them, 0.01..0.03 s for both IMUs).
  std::size_t first_ots = 0;
  while (ev[first_ots].kind != StreamEvent::Kind::ots) ++first_ots;
  CHECK(first_ots >= 4);
  CHECK(first_ots <= 8);
  int n_imu = 0, n_ots = 0;
  for_each_in_arrival_order(run.stream, [&](const ImuSample&) { ++n_imu; }, [&](const OtsSample&) { ++n_ots; });
  CHECK(n_imu == 2000);
  CHECK(n_ots == 201);
}

TEST_CASE("Arrival order is a stable sort also of streams out of order", "[stream]") {
  // Ties between the streams and within them, OTS frames in order and out of order (an arrival
  // jitter larger than the frame period), IMU readings out of order (a recording's).
  const auto reference = [](const SampleStream& st) {
    std::vector<StreamEvent> ev;
    for (std::size_t i = 0; i < st.imu.size(); ++i) ev.push_back({st.imu[i].t_ns, StreamEvent::Kind::imu, i});
    for (std::size_t i = 0; i < st.ots.size(); ++i) ev.push_back({st.ots[i].arrival_ns, StreamEvent::Kind::ots, i});
    std::stable_sort(ev.begin(), ev.end(), [](const StreamEvent& x, const StreamEvent& y) {
      if (x.arrival_ns != y.arrival_ns) return x.arrival_ns < y.arrival_ns;
      return x.kind == StreamEvent::Kind::imu && y.kind == StreamEvent::Kind::ots;
    });
    return ev;
  };
  for (const bool shuffled : {false, true}) {
    SampleStream st;
    for (int k = 0; k < 200; ++k) {
      ImuSample s;
      s.t_ns = (k / 2) * 10;  // pairs at equal times
      st.imu.push_back(s);
    }
    for (int k = 0; k < 60; ++k) {
      OtsSample o;
      o.arrival_ns = shuffled ? ((k * 37) % 60) * 15 : k * 15 + (k % 3 == 0 ? 5 : 0);  // ties with IMU times
      st.ots.push_back(o);
    }
    if (shuffled) std::swap(st.imu[10], st.imu[150]);
    const auto got = arrival_order(st);
    const auto want = reference(st);
    REQUIRE(got.size() == want.size());
    for (std::size_t i = 0; i < got.size(); ++i) {
      REQUIRE(got[i].kind == want[i].kind);
      REQUIRE(got[i].index == want[i].index);
    }
  }
}

TEST_CASE("CSV round trip is exact", "[stream][csv]") {
  const SensorRun run = simulate_sensors(ten_seconds(), suite(), 9, 0);
  const auto dir = temp_dir("roundtrip");
  write_stream_csv(dir, run.stream);
  write_truth_csv(dir / "truth.csv", ten_seconds().samples);

  const auto imu = read_imu_csv(dir / "imu.csv");
  REQUIRE(imu.size() == run.stream.imu.size());
  for (std::size_t i = 0; i < imu.size(); ++i) {
    REQUIRE(imu[i].t_ns == run.stream.imu[i].t_ns);
    REQUIRE(imu[i].imu == run.stream.imu[i].imu);
    REQUIRE(same_bits(imu[i].gyro_rad_s, run.stream.imu[i].gyro_rad_s));
    REQUIRE(same_bits(imu[i].accel_m_s2, run.stream.imu[i].accel_m_s2));
  }
  const OtsCsv ots = read_ots_csv(dir / "ots.csv");
  REQUIRE(ots.samples.size() == run.stream.ots.size());
  REQUIRE(ots.reasons == run.stream.ots_reason);
  for (std::size_t i = 0; i < ots.samples.size(); ++i) {
    const OtsSample& a = ots.samples[i];
    const OtsSample& b = run.stream.ots[i];
    REQUIRE(a.t_ns == b.t_ns);
    REQUIRE(a.arrival_ns == b.arrival_ns);
    REQUIRE(a.visible == b.visible);
    REQUIRE(a.spheres_seen == b.spheres_seen);
    REQUIRE(same_bits(a.q_OM, b.q_OM));
    REQUIRE(same_bits(a.p_OM_O, b.p_OM_O));
  }
  // truth.csv is rounded to 12 decimals: equal to 5e-13 (+ the rounding of x * 1e12, < 1e-14 for
  // |x| < 50), and exact where the value has 12 or fewer decimals.
  const TruthTrajectory truth = read_truth_trajectory(dir / "truth.csv", ten_seconds().rig);
  REQUIRE(truth.samples.size() == ten_seconds().samples.size());
  CHECK(truth.dt_ns == 1'000'000);
  double worst = 0.0;
  const auto diff = [&](const auto& a, const auto& b) { worst = std::max(worst, (a.coeffs() - b.coeffs()).cwiseAbs().maxCoeff()); };
  const auto diffv = [&](const Vec3& a, const Vec3& b) { worst = std::max(worst, (a - b).cwiseAbs().maxCoeff()); };
  for (std::size_t i = 0; i < truth.samples.size(); ++i) {
    const TruthSample& a = truth.samples[i];
    const TruthSample& b = ten_seconds().samples[i];
    REQUIRE(a.t_ns == b.t_ns);
    REQUIRE(a.sphere_visible_mask == b.sphere_visible_mask);
    diff(a.q_OM, b.q_OM);
    diff(a.q_OI1, b.q_OI1);
    diff(a.q_OI2, b.q_OI2);
    diffv(a.p_OM_O, b.p_OM_O);
    diffv(a.p_OT_O, b.p_OT_O);
    diffv(a.omega_I1_I1, b.omega_I1_I1);
    diffv(a.omega_I2_I2, b.omega_I2_I2);
    diffv(a.f_I1_I1, b.f_I1_I1);
    diffv(a.f_I2_I2, b.f_I2_I2);
    worst = std::max(worst, std::abs(a.stage_angle_rad - b.stage_angle_rad));
  }
  CHECK(worst <= 5.1e-13);
  CHECK(worst > 0.0);  // it is a rounding, not exact
  // The fixed form: trailing zeros dropped, exact for short decimals, sign kept.
  TruthSample simple;
  simple.p_OM_O = Vec3(0.25, -3.0, 1e-13);
  simple.f_I1_I1 = Vec3(1.000000000001, -0.5, 2.5e7);  // 2.5e7 >= 9e6: shortest exact form
  const std::string line = format_truth_csv(std::span(&simple, 1)).substr(kTruthCsvHeader.size() + 1);
  CHECK_THAT(line, Catch::StartsWith("0,1,0,0,0,0.25,-3,0,"));
  CHECK_THAT(line, Catch::Contains(",1.000000000001,-0.5,2.5e+07,"));
  // The reason column is optional: a file without it reads with no reasons.
  const OtsCsv plain = parse_ots_csv(format_ots_csv(run.stream.ots));
  CHECK(plain.reasons.empty());
  CHECK(plain.samples.size() == run.stream.ots.size());
  // Windows line ends are accepted.
  std::string crlf;
  for (const char ch : format_imu_csv(std::span(run.stream.imu).first(3))) {
    if (ch == '\n') crlf.push_back('\r');
    crlf.push_back(ch);
  }
  CHECK(parse_imu_csv(crlf).size() == 3);
  std::filesystem::remove_all(dir);
}

TEST_CASE("A malformed row names its file, line and column", "[stream][csv]") {
  const std::string header = std::string(kImuCsvHeader) + "\n";
  const std::string good = "10000000,I1,0.1,0.2,0.3,0,0,9.8\n";
  auto error_of = [](auto&& fn) -> std::string {
    try {
      fn();
    } catch (const CsvError& e) {
      return e.what();
    }
    return "no error";
  };
  // Line 3, field gyro_y starts at column 21 ("20000000,I2,0.1," is 16 characters... counted
  // below rather than by hand).
  const std::string bad_row = "20000000,I2,0.1,abc,0.3,0,0,9.8\n";
  const std::size_t col = bad_row.find("abc") + 1;
  CHECK(error_of([&] { parse_imu_csv(header + good + bad_row, "run/imu.csv"); }) ==
        "run/imu.csv:3:" + std::to_string(col) + ": field 'gyro_y': expected a number, got 'abc'");
  try {
    parse_imu_csv(header + good + bad_row, "x.csv");
  } catch (const CsvError& e) {
    CHECK(e.line() == 3);
    CHECK(e.column() == col);
    CHECK(e.file() == "x.csv");
  }
  CHECK_THAT(error_of([&] { parse_imu_csv(header + "10000000,I3,0,0,0,0,0,0\n"); }),
             Catch::StartsWith("imu.csv:2:10: field 'sensor'"));
  CHECK_THAT(error_of([&] { parse_imu_csv(header + "10000000,I1,0,0,0,0,0\n"); }),
             Catch::StartsWith("imu.csv:2:") && Catch::Contains("missing field 'accel_z'"));
  CHECK_THAT(error_of([&] { parse_imu_csv(header + "10000000,I1,0,0,0,0,0,0,7\n"); }),
             Catch::StartsWith("imu.csv:2:") && Catch::Contains("too many fields"));
  CHECK_THAT(error_of([&] { parse_imu_csv(header + good + "5,I1,0,0,0,0,0,0\n"); }),
             Catch::StartsWith("imu.csv:3:1:") && Catch::Contains("before the previous"));
  CHECK_THAT(error_of([&] { parse_imu_csv("t_ns,sensor,gyro\n"); }), Catch::StartsWith("imu.csv:1:"));
  CHECK_THAT(error_of([&] { parse_imu_csv(""); }), Catch::StartsWith("imu.csv:1:1: empty file"));
  CHECK_THAT(error_of([&] { parse_imu_csv(header + "10000000,I1,0,nan,0,0,0,0\n"); }), Catch::Contains("not finite"));

  const std::string ots_header = std::string(kOtsCsvHeader) + ",reason\n";
  CHECK_THAT(error_of([&] { parse_ots_csv(ots_header + "0,30000000,1,4,2,0,0,0,0,0,1,visible\n"); }),
             Catch::StartsWith("ots.csv:2:") && Catch::Contains("not unit"));
  CHECK_THAT(error_of([&] { parse_ots_csv(ots_header + "0,30000000,1,4,1,0,0,0,0,0,1,scheduled\n"); }),
             Catch::Contains("contradicts visible = 1"));
  CHECK_THAT(error_of([&] { parse_ots_csv(ots_header + "0,30000000,0,0,1,0,0,0,0,0,0,eclipse\n"); }),
             Catch::Contains("unknown reason 'eclipse'"));
  CHECK_THAT(error_of([&] { read_imu_csv("/nonexistent/dir/imu.csv"); }), Catch::StartsWith("/nonexistent/dir/imu.csv:0:0: cannot open"));
}

TEST_CASE("Hidden reasons print and parse", "[stream][occlusion]") {
  const OtsHidden r = OtsHidden::scheduled | OtsHidden::line_of_sight;
  CHECK(to_string(r) == "scheduled|line_of_sight");
  CHECK(to_string(OtsHidden::visible) == "visible");
  OtsHidden back;
  REQUIRE(parse_ots_hidden("scheduled|line_of_sight", back));
  CHECK(back == r);
  CHECK_FALSE(parse_ots_hidden("scheduled|", back));
  CHECK_FALSE(parse_ots_hidden("", back));
}

TEST_CASE("A second session of a run keeps the turn-on draws and redraws the noise", "[stream]") {
  // simulate_sensors_session models the calibration recorded after the same power-on as the
  // tracking run: biases, scale and misalignment are the run's; noise streams are new.
  SensorSuiteParams p;
  const SensorRun track = simulate_sensors(ten_seconds(), p, 5, 2);
  const SensorRun cal = simulate_sensors_session(ten_seconds(), p, 5, 2, "calibration");
  const SensorRun cal2 = simulate_sensors_session(ten_seconds(), p, 5, 2, "calibration");
  const SensorRun plain = simulate_sensors_session(ten_seconds(), p, 5, 2, "");
  CHECK(cal.imu2_turn_on.gyro_bias == track.imu2_turn_on.gyro_bias);
  CHECK(cal.imu1_turn_on.accel_bias == track.imu1_turn_on.accel_bias);
  CHECK(cal.imu2_turn_on.gyro_misalignment == track.imu2_turn_on.gyro_misalignment);
  CHECK(format_imu_csv(cal.stream.imu) != format_imu_csv(track.stream.imu));
  CHECK(format_ots_csv(cal.stream.ots) != format_ots_csv(track.stream.ots));
  CHECK(format_imu_csv(cal.stream.imu) == format_imu_csv(cal2.stream.imu));
  CHECK(format_imu_csv(plain.stream.imu) == format_imu_csv(track.stream.imu));
  CHECK(simulate_sensors_session(ten_seconds(), p, 5, 3, "calibration").imu2_turn_on.gyro_bias !=
        track.imu2_turn_on.gyro_bias);
}

namespace {
std::string file_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
}  // namespace

TEST_CASE("truth.csv written while the truth is published in chunks equals the one written at once", "[stream][csv]") {
  const std::vector<TruthSample>& samples = ten_seconds().samples;
  const auto dir = temp_dir("progress");
  write_truth_csv(dir / "whole.csv", samples);
  // A recorder that publishes uneven chunks (one sample, then growing), a reader that writes them.
  TruthProgress progress;
  std::thread reader([&] { write_truth_csv(dir / "streamed.csv", progress); });
  progress.start(samples.data());
  std::size_t n = 0;
  for (std::size_t chunk = 1; n < samples.size(); chunk = chunk * 3 + 1) {
    n = std::min(samples.size(), n + chunk);
    if (n < samples.size()) progress.publish(n);
  }
  progress.finish(samples.size());
  reader.join();
  const std::string whole = file_text(dir / "whole.csv");
  CHECK(whole.size() > samples.size() * 100);
  CHECK(file_text(dir / "streamed.csv") == whole);
  std::filesystem::remove_all(dir);
}

TEST_CASE("An abandoned recording stops its reader before abandon returns", "[stream][csv]") {
  const std::vector<TruthSample>& samples = ten_seconds().samples;
  const auto dir = temp_dir("abandon");
  TruthProgress progress;
  progress.start(samples.data());
  progress.publish(2500);
  std::string error;
  std::thread reader([&] {
    try {
      write_truth_csv(dir / "partial.csv", progress);
    } catch (const std::runtime_error& e) {
      error = e.what();
    }
  });
  progress.abandon();  // returns only once the reader has left: the samples could be freed now
  reader.join();
  // The writer says so, having written at most what was published.
  CHECK_THAT(error, Catch::Matchers::Contains("partial.csv") && Catch::Matchers::Contains("the recording failed"));
  const std::string text = file_text(dir / "partial.csv");
  const auto rows = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
  CHECK(rows <= 2501);
  // A reader that starts after the abandonment reads nothing and says so.
  CHECK_THROWS_AS(write_truth_csv(dir / "late.csv", progress), std::runtime_error);
  std::filesystem::remove_all(dir);
}
