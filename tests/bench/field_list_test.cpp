// One field list per config (fusion/name_value.hpp, bench/scenario/archive.hpp): the strict reader,
// the JSON echo and the YAML writer all walk a struct's Serialize, and the defaults are only the
// member initialisers.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "bench/scenario/archive.hpp"
#include "bench/scenario/scenario.hpp"
#include "bench/studies/replay_calibration.hpp"
#include "bench/studies/tune.hpp"
#include "sim/sensors/imu_model.hpp"
#include "tests/support/temp_dir.hpp"

using namespace otsimu;
using otsimu::testing::TempDir;

namespace {

// A config of every kind of field.
struct Probe {
  enum class Mode { kFast, kSlow };
  static constexpr std::pair<std::string_view, Mode> kModeNames[] = {{"fast", Mode::kFast}, {"slow", Mode::kSlow}};
  double rate_hz = 20.0;
  double delay_s = 0.002;  // written in ms
  int count = 3;
  bool enabled = true;
  std::string label = "probe";
  Mode mode = Mode::kSlow;
  Vec3 offset_m = Vec3(0.1, -0.2, 0.3);
  std::optional<double> limit;
  std::vector<double> weights = {1.0, 2.0};
  std::vector<std::pair<double, double>> windows;
  NoiseTuning tuning;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit(OTSIMU_NVP(rate_hz).in(Range::between(1, 1000)));
    a->Visit(MakeNameValue("delay_ms", &delay_s).unit(1e-3, 1e3));
    a->Visit(OTSIMU_NVP(count).in(Range::between(0, 10)));
    a->Visit(OTSIMU_NVP(enabled));
    a->Visit(OTSIMU_NVP(label));
    a->Visit(OTSIMU_NVP(mode).names(kModeNames));
    a->Visit(OTSIMU_NVP(offset_m));
    a->Visit(OTSIMU_NVP(limit).in(Range::positive()));
    a->Visit(OTSIMU_NVP(weights));
    a->VisitMaps("windows", &windows, false, [&](auto* w, std::pair<double, double>& win, std::size_t) {
      w->Visit(MakeNameValue("start_s", &win.first).required());
      w->Visit(MakeNameValue("end_s", &win.second).required());
      if (win.second <= win.first) w->Fail("end_s", "must be greater than start_s");
    });
    a->Visit(OTSIMU_NVP(tuning));
  }
  bool operator==(const Probe& o) const {
    return rate_hz == o.rate_hz && delay_s == o.delay_s && count == o.count && enabled == o.enabled &&
           label == o.label && mode == o.mode && offset_m == o.offset_m && limit == o.limit && weights == o.weights &&
           windows == o.windows && tuning.gyro_noise_scale == o.tuning.gyro_noise_scale &&
           tuning.ots_position_scale == o.tuning.ots_position_scale;
  }
};

template <class T>
T read(const std::string& yaml, Json* echo = nullptr, const std::string& file = "probe.yaml") {
  const YamlReader r(parse_yaml_string(yaml, file));
  YamlReadArchive a(r, echo);
  T t;
  t.Serialize(&a);
  r.finish();
  return t;
}

template <class T>
std::string yaml_of(T t) {
  YamlWriteArchive a;
  t.Serialize(&a);
  return a.str();
}

template <class T>
Json json_of(T t) {
  Json j = Json::object();
  JsonWriteArchive a(&j);
  t.Serialize(&a);
  return j;
}

std::string error_of(const std::string& yaml) {
  try {
    (void)read<Probe>(yaml);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("One field list: read and echoed by the same list", "[field_list]") {
  Json echo = Json::object();
  const Probe p = read<Probe>(
      "rate_hz: 50\ndelay_ms: 4\nmode: fast\nlimit: 2.5\nwindows:\n  - {start_s: 1, end_s: 2}\n"
      "tuning: {gyro_noise_scale: 3}\n",
      &echo);
  CHECK(p.rate_hz == 50.0);
  CHECK(p.delay_s == 4e-3);
  CHECK(p.mode == Probe::Mode::kFast);
  CHECK(p.limit == 2.5);
  REQUIRE(p.windows.size() == 1);
  CHECK(p.windows[0] == std::pair<double, double>(1.0, 2.0));
  CHECK(p.tuning.gyro_noise_scale == 3.0);
  // The echo: every key in the list's order, defaults included, in the written units.
  CHECK(echo == json_of(p));
  CHECK(echo["delay_ms"] == Json(4.0));
  CHECK(echo["count"] == Json(3));
  CHECK(echo["mode"] == Json("fast"));
}

TEST_CASE("One field list: what the YAML writer writes reads back equal", "[field_list]") {
  Probe p;
  p.rate_hz = 0.1 + 0.2 + 100;  // not a short decimal: the shortest text that reads back
  p.delay_s = 7e-3;
  p.mode = Probe::Mode::kFast;
  p.label = "two words: yes";
  p.limit = 1.0 / 3.0;
  p.windows = {{1.0, 2.5}, {3.0, 4.0}};
  p.tuning.ots_position_scale = 0.25;
  const std::string text = yaml_of(p);
  CHECK(read<Probe>(text) == p);
  CHECK(text.find("mode: fast\n") != std::string::npos);
  CHECK(text.find("delay_ms: 7\n") != std::string::npos);
}

TEST_CASE("One field list: a default only in the initialiser", "[field_list]") {
  // Written from a default-constructed struct and read back into one whose values all differ:
  // the defaults come back, so the list carries every field and no default is written elsewhere.
  CHECK(read<Probe>(yaml_of(Probe{})) == Probe{});
  const sensors::ImuParams d;
  const std::string text = yaml_of(d);
  sensors::ImuParams back = sensors::ImuParams::ideal(7.0);
  {
    const YamlReader r(parse_yaml_string(text, "imu.yaml"));
    YamlReadArchive a(r, nullptr);
    back.Serialize(&a);
    r.finish();
  }
  const auto near = [](const Vec3& a, const Vec3& b) { return (a - b).norm() <= 1e-15 * (1 + b.norm()); };
  CHECK(back.rate_hz == d.rate_hz);
  CHECK(back.gyroscope_noise_density == d.gyroscope_noise_density);
  CHECK(back.accelerometer_random_walk == d.accelerometer_random_walk);
  CHECK(near(back.gyro.turn_on_bias_sigma, d.gyro.turn_on_bias_sigma));
  CHECK(near(back.accel.turn_on_bias_sigma, d.accel.turn_on_bias_sigma));
  CHECK(std::abs(back.gyro.range - d.gyro.range) <= 1e-12 * d.gyro.range);
  CHECK(std::isinf(back.gyro.bias_change.step_time_s));  // "never" written as -1
  CHECK(std::abs(back.gyro.misalignment_sigma_rad - d.gyro.misalignment_sigma_rad) <= 1e-17);
  CHECK(text.find("  range_deg_s: ") != std::string::npos);
  CHECK(text.find("bias_step_time_s: -1\n") != std::string::npos);
  // A scenario's FilterSpec and OtsSpec the same way.
  CHECK(json_of(read<bench::OtsSpec>(yaml_of(bench::OtsSpec{}))) == json_of(bench::OtsSpec{}));
  bench::FilterSpec eskf;
  eskf.name = "eskf";
  CHECK(json_of(read<bench::FilterSpec>(yaml_of(eskf))) == json_of(eskf));
  CHECK(yaml_of(eskf).find("robust_probability") == std::string::npos);  // unset: not written
}

TEST_CASE("One field list: unknown keys, types and ranges keep file line column and key", "[field_list]") {
  CHECK(error_of("rate_hz: 20\ntunning: {}\n") == "probe.yaml:2:1: tunning: unknown key; did you mean 'tuning'?");
  CHECK(error_of("tuning:\n  gyro_noise_scal: 2\n") ==
        "probe.yaml:2:3: tuning.gyro_noise_scal: unknown key; did you mean 'gyro_noise_scale'?");
  CHECK(error_of("rate_hz: 2000\n") == "probe.yaml:1:10: rate_hz: expected a number in [1, 1000], got 2000");
  CHECK(error_of("mode: fats\n") ==
        "probe.yaml:1:7: mode: expected one of {fast, slow}, got \"fats\"; did you mean 'fast'?");
  CHECK(error_of("windows:\n  - {start_s: 2, end_s: 1}\n") ==
        "probe.yaml:2:25: windows[0].end_s: must be greater than start_s");
  CHECK(error_of("windows:\n  - {start_s: 2}\n") == "probe.yaml:2:5: windows[0].end_s: missing required key");
  CHECK(error_of("limit: 0\n") == "probe.yaml:1:8: limit: expected a number > 0, got 0");
}

TEST_CASE("The writers go through the lists: imu.yaml tuned.yaml calibration.yaml", "[field_list]") {
  TempDir dir("field_list");
  {  // Kalibr imu.yaml: one pair, the topic and the rate, units as comments; reads back.
    bench::KalibrImu k;
    k.gyroscope_noise_density = 1.5e-4;
    k.gyroscope_random_walk = 2e-6;
    k.rostopic = "/imu0";
    k.update_rate = 200.0;
    const std::string text = bench::kalibr_imu_yaml(k, 6);
    CHECK(text ==
          "gyroscope_noise_density: 0.00015   # [rad/s/sqrt(Hz)]\ngyroscope_random_walk: 2e-06   # "
          "[rad/s^2/sqrt(Hz)]\nrostopic: /imu0\nupdate_rate: 200\n");
    std::ofstream(dir.path / "imu.yaml") << text;
    const bench::KalibrImu back = bench::load_kalibr_imu(dir.path / "imu.yaml");
    CHECK(back.gyroscope_noise_density == 1.5e-4);
    CHECK(!back.accelerometer_noise_density);
    CHECK(back.rostopic == "/imu0");
  }
  {  // tuned.yaml: the searched keys only, in the list's order.
    NoiseTuning t;
    t.gyro_noise_scale = 2.5;
    t.ots_orientation_scale = 0.5;
    const bench::ParameterSpace space = bench::make_parameter_space({"ots_orientation_scale", "gyro_noise_scale"});
    CHECK(bench::tuned_yaml("eskf", t, space) ==
          "tuning:\n  eskf:\n    gyro_noise_scale: 2.5\n    ots_orientation_scale: 0.5\n");
  }
  {  // calibration.yaml: reads back exactly.
    FusionCalibration c;
    c.q_MI2 = Quat(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()));
    c.accel_bias_I1 = Vec3(0.01, -0.02, 1.0 / 3.0);
    c.p_MT_M = Vec3(0.0, 0.0, 0.123);
    bench::ReplayCalibrationFile f = bench::replay_calibration_file(c);
    f.rest_s = 2.5;
    f.q_OI1_fully_observable = false;
    std::ofstream(dir.path / "calibration.yaml") << bench::replay_calibration_yaml(f);
    const bench::ReplayCalibration back = bench::load_replay_calibration(dir.path / "calibration.yaml");
    CHECK(back.fusion.q_MI2.coeffs().isApprox(c.q_MI2.coeffs(), 1e-15));
    CHECK(back.fusion.accel_bias_I1 == c.accel_bias_I1);
    CHECK((back.fusion.p_MT_M - c.p_MT_M).norm() < 1e-15);
    CHECK(back.rest_s == 2.5);
    CHECK(!back.fusion.q_OI1_known);
    CHECK(back.defaulted == std::vector<std::string>{});
  }
}
