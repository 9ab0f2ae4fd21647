// The real-rig steps of `otsimu replay` (bench/studies/real_rig.hpp) on small synthetic streams.
#include <catch2/catch.hpp>

#include <cmath>

#include "bench/studies/real_rig.hpp"
#include "fusion/so3.hpp"

using namespace otsimu;
using namespace otsimu::bench;

namespace {

// IMU2 at 100 Hz: still until `still_s`, then turning about z at 1 rad/s.
sensors::SampleStream imu_stream(double duration_s, double still_s, double noise = 1e-4) {
  sensors::SampleStream s;
  for (int i = 0; i * 0.01 < duration_s; ++i) {
    ImuSample x;
    x.t_ns = s_to_ns(i * 0.01);
    x.imu = ImuId::I2;
    const double wobble = noise * std::sin(i * 1.7);  // a deterministic stand-in for noise
    x.gyro_rad_s = Vec3(wobble, -wobble, (i * 0.01 >= still_s ? 1.0 : 0.0) + wobble);
    x.accel_m_s2 = Vec3(wobble, wobble, kStandardGravity + (i * 0.01 >= still_s ? 0.5 * std::sin(i * 0.3) : wobble));
    s.imu.push_back(x);
  }
  return s;
}

OtsSample frame(double t) {
  OtsSample o;
  o.t_ns = o.arrival_ns = s_to_ns(t);
  o.visible = true;
  return o;
}

}  // namespace

TEST_CASE("the start-up rest is found where the IMU starts to move", "[replay]") {
  const RestDetection r = detect_startup_rest(imu_stream(20, 8));
  CHECK(ns_to_s(r.end_ns) > 7.0);
  CHECK(ns_to_s(r.end_ns) < 8.0);
  CHECK_THROWS_WITH(detect_startup_rest(imu_stream(20, 0.3)), Catch::Contains("give --rest SECONDS"));
  CHECK_THROWS_WITH(detect_startup_rest(imu_stream(20, 100)), Catch::Contains("never moves"));
}

TEST_CASE("a steady turn that keeps the IMU quiet is not taken for the rest: the OTS sees it turn", "[replay]") {
  // Still for 6 s as far as the IMU's variance can tell, but the OTS sees the marker turn at
  // 0.05 rad/s from 3 s on (a steady rate leaves a gyro's variance alone).
  sensors::SampleStream s = imu_stream(20, 8);
  for (int i = 0; i < 400; ++i) {
    OtsSample o = frame(i * 0.05);
    const double t = i * 0.05;
    o.q_OM = so3::exp_quat(Vec3(0, 0, t > 3 ? 0.05 * (t - 3) : 0.0));
    s.ots.push_back(o);
  }
  const RestDetection r = detect_startup_rest(s);
  CHECK(ns_to_s(r.end_ns) < 3.0 + 0.5 * kRadPerDeg / 0.05);
  CHECK(ns_to_s(r.end_ns) > 2.0);
}

TEST_CASE("thinning keeps one frame per tracker period and gives the others to the reference", "[replay]") {
  std::vector<OtsSample> f;
  for (int i = 0; i < 2000; ++i) f.push_back(frame(i * 0.0035));  // 285.7 Hz, 7 s
  const ThinnedOts t = thin_ots(f, 20.0);
  CHECK(t.kept.size() == 140);
  CHECK(t.kept.size() + t.reference.size() == f.size());
  // The first frame at or after each 50 ms tick: spacings within one frame of the period, no drift.
  for (std::size_t i = 1; i < t.kept.size(); ++i) {
    const double dt = ns_to_s(t.kept[i].t_ns - t.kept[i - 1].t_ns);
    CHECK(dt > 0.05 - 0.0035);
    CHECK(dt < 0.05 + 0.0035);
  }
  CHECK(ns_to_s(t.kept.back().t_ns - t.kept.front().t_ns) == Approx(0.05 * 139).margin(0.0035));
  CHECK_THROWS(thin_ots(f, 0.0));
}

TEST_CASE("windows are placed in time order during movement, each after enough visible time", "[replay]") {
  const std::vector<Span> movement = {{s_to_ns(10), s_to_ns(40)}, {s_to_ns(50), s_to_ns(80)}};
  WindowPlacement p;
  p.count = 4;
  p.length_s = 5;
  p.min_visible_s = 5;
  const std::vector<Span> w = place_windows(movement, s_to_ns(5), s_to_ns(90), p);
  REQUIRE(w.size() == 4);
  TimeNs free_from = s_to_ns(5);
  for (const auto& [a, b] : w) {
    CHECK(b - a == s_to_ns(5));
    CHECK(a >= free_from + s_to_ns(5));
    const bool inside = (a >= movement[0].first && b <= movement[0].second) || (a >= movement[1].first && b <= movement[1].second);
    CHECK(inside);
    free_from = b;
  }
  p.count = 9;
  CHECK_THROWS_WITH(place_windows(movement, s_to_ns(5), s_to_ns(90), p), Catch::Contains("fit inside the movement"));
}

TEST_CASE("movement spans come from the gyro rate", "[replay]") {
  const std::vector<Span> m = movement_from_gyro(imu_stream(20, 8), Vec3::Zero());
  REQUIRE(m.size() == 1);
  CHECK(std::abs(ns_to_s(m[0].first) - 8.0) < 0.3);
}

TEST_CASE("faults are added to what the filters see from their start on", "[replay]") {
  sensors::SampleStream s = imu_stream(10, 5);
  for (int i = 0; i < 200; ++i) s.ots.push_back(frame(i * 0.05));
  const sensors::SampleStream before = s;
  FaultInjection f;
  f.at_ns = s_to_ns(5);
  f.bias_step_rad_s = Vec3(0.01, 0.02, 0.03);
  f.bias_ramp_rad_s2 = Vec3(0.001, 0, 0);
  f.dropout_probability = 0.5;
  const std::size_t hidden = inject_faults(s, f);
  CHECK(hidden > 30);
  CHECK(hidden < 70);
  for (std::size_t i = 0; i < s.imu.size(); ++i) {
    const double t = ns_to_s(s.imu[i].t_ns);
    const Vec3 d = s.imu[i].gyro_rad_s - before.imu[i].gyro_rad_s;
    if (t < 5) CHECK(d.norm() == 0.0);
    else CHECK((d - (Vec3(0.01, 0.02, 0.03) + Vec3(0.001, 0, 0) * (t - 5))).norm() < 1e-12);
  }
  for (std::size_t i = 0; i < 100; ++i) CHECK(s.ots[i].visible);  // before the faults start
}

TEST_CASE("units that cannot be right at rest are named", "[replay]") {
  sensors::SampleStream s = imu_stream(10, 5);
  for (ImuSample& x : s.imu) x.accel_m_s2 /= kStandardGravity;  // g0 read as m/s^2
  CHECK_THROWS_WITH(check_rest_units(s, 0, s_to_ns(4), "imu.csv"), Catch::Contains("look like g0"));
  s = imu_stream(10, 5);
  for (ImuSample& x : s.imu) x.gyro_rad_s += Vec3(0.5, 0, 0);  // 0.5 deg/s bias read as rad/s
  CHECK_THROWS_WITH(check_rest_units(s, 0, s_to_ns(4), "imu.csv"), Catch::Contains("deg/s data declared as rad/s"));
  CHECK_NOTHROW(check_rest_units(imu_stream(10, 5), 0, s_to_ns(4), "imu.csv"));
  CHECK_THROWS_WITH(check_time_rate(s_to_ns(3.5e-3) * 1000, "imu.csv", "s"), Catch::Contains("looks like ms"));
  CHECK_NOTHROW(check_time_rate(s_to_ns(3.5e-3), "imu.csv", "ns"));
  CHECK_THROWS_WITH(check_gyro_scale(57.3, "rec"), Catch::Contains("rad/s data declared as deg/s"));
  CHECK_NOTHROW(check_gyro_scale(1.003, "rec"));
}
