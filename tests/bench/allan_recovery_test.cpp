// `otsimu allan`'s analysis (fusion/characterisation/allan.hpp: the overlapping ADEV curve on
// its default grid, then fit_allan_noise with its defaults, exactly the calls cmd_allan.cpp
// makes) recovers the Kalibr densities of a simulated still IMU (sim/sensors/imu_model.hpp).
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <vector>

#include "bench/scenario/scenario.hpp"
#include "bench/scenario/yaml_strict.hpp"
#include "fusion/characterisation/allan.hpp"
#include "sim/sensors/imu_model.hpp"

using namespace otsimu;
namespace ch = otsimu::characterisation;

namespace {

struct Recovered {
  Vec3 gyro_white, gyro_walk, accel_white, accel_walk;
};

// A still IMU with only white noise and a bias random walk, `duration_s` at `params.rate_hz`.
Recovered characterise(const sensors::ImuParams& params, double duration_s, std::uint64_t seed) {
  sensors::ImuModel imu(params, ImuId::I2, Rng(seed));
  const auto n = static_cast<std::size_t>(duration_s * params.rate_hz);
  std::array<std::vector<double>, 6> series;
  for (auto& s : series) s.reserve(n);
  const Vec3 f_still(0, 0, kStandardGravity);
  for (std::size_t k = 1; k <= n; ++k) {
    const ImuSample x = imu.measure(static_cast<TimeNs>(k) * imu.period_ns(), Vec3::Zero(), f_still);
    for (int a = 0; a < 3; ++a) {
      series[static_cast<std::size_t>(a)].push_back(x.gyro_rad_s[a]);
      series[static_cast<std::size_t>(a) + 3].push_back(x.accel_m_s2[a]);
    }
  }
  Recovered r;
  const double tau0 = 1.0 / params.rate_hz;
  for (int a = 0; a < 3; ++a) {
    const auto g = ch::fit_allan_noise(ch::overlapping_adev_curve(series[static_cast<std::size_t>(a)], tau0));
    const auto f = ch::fit_allan_noise(ch::overlapping_adev_curve(series[static_cast<std::size_t>(a) + 3], tau0));
    r.gyro_white[a] = g.white_density;
    r.gyro_walk[a] = g.random_walk;
    r.accel_white[a] = f.white_density;
    r.accel_walk[a] = f.random_walk;
  }
  return r;
}

sensors::ImuParams still_imu() {
  sensors::ImuParams p = sensors::ImuParams::ideal(100.0);
  // The paper's gyro white noise; random walks large enough that their +1/2 slope dominates
  // from a few seconds on (crossover tau = sqrt(3) N / K: 1.5 s gyro, 2.5 s accelerometer), so
  // 9600 s of record pins K down: over 13 seeds x 3 axes the worst K was 3.6 % off (2400 s gave
  // 11 %, too close to the 10 % asked). The project's default 2e-6 would put the crossover at
  // 75 s and need days of record for the same precision.
  p.gyroscope_noise_density = 8.727e-5;
  p.gyroscope_random_walk = 1.0e-4;
  p.accelerometer_noise_density = 2.94e-3;
  p.accelerometer_random_walk = 2.0e-3;
  return p;
}

void check_within(const Vec3& got, double want, double rel) {
  for (int a = 0; a < 3; ++a) {
    INFO("axis " << a << ": " << got[a] << " vs " << want);
    CHECK(std::abs(got[a] / want - 1.0) < rel);
  }
}

}  // namespace

TEST_CASE("allan: a simulated still IMU's Kalibr densities are recovered within 10 %", "[allan]") {
  const sensors::ImuParams p = still_imu();
  const Recovered r = characterise(p, 9600.0, 7);
  check_within(r.gyro_white, p.gyroscope_noise_density, 0.10);
  check_within(r.gyro_walk, p.gyroscope_random_walk, 0.10);
  check_within(r.accel_white, p.accelerometer_noise_density, 0.10);
  check_within(r.accel_walk, p.accelerometer_random_walk, 0.10);
  // The white density is the better-determined figure (every short tau): much closer than 10 %.
  check_within(r.gyro_white, p.gyroscope_noise_density, 0.03);
}

TEST_CASE("allan: recovery within 10 % holds over seeds", "[allan][slow]") {
  const sensors::ImuParams p = still_imu();
  for (std::uint64_t seed = 100; seed < 112; ++seed) {
    INFO("seed " << seed);
    const Recovered r = characterise(p, 9600.0, seed);
    check_within(r.gyro_white, p.gyroscope_noise_density, 0.10);
    check_within(r.gyro_walk, p.gyroscope_random_walk, 0.10);
    check_within(r.accel_white, p.accelerometer_noise_density, 0.10);
    check_within(r.accel_walk, p.accelerometer_random_walk, 0.10);
  }
}

TEST_CASE("Kalibr imu.yaml: read, applied to an IMU model, errors with positions", "[allan][kalibr]") {
  const auto dir = std::filesystem::temp_directory_path() / "otsimu_kalibr_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream(dir / "imu.yaml") << "#Accelerometers\n"
                                       "accelerometer_noise_density: 1.86e-03   #Noise density (continuous-time)\n"
                                       "accelerometer_random_walk:   4.33e-04   #Bias random walk\n"
                                       "gyroscope_noise_density:     1.87e-04\n"
                                       "gyroscope_random_walk:       2.66e-05\n"
                                       "rostopic:                    /imu0\n"
                                       "update_rate:                 200.0\n";
  }
  const bench::KalibrImu k = bench::load_kalibr_imu(dir / "imu.yaml");
  sensors::ImuParams p;
  const double scale_before = p.gyro.scale_factor_sigma.x();
  bench::apply_kalibr_imu(k, p);
  CHECK(p.gyroscope_noise_density == 1.87e-4);
  CHECK(p.accelerometer_random_walk == 4.33e-4);
  CHECK(p.rate_hz == 200.0);
  CHECK(p.gyro.scale_factor_sigma.x() == scale_before);  // the other terms are left alone
  CHECK(k.rostopic == "/imu0");
  {
    std::ofstream(dir / "bad.yaml") << "accelerometer_noise_density: 1e-3\naccelerometer_random_walk: 1e-4\n"
                                       "gyroscope_noise_density: -1\ngyroscope_random_walk: 1e-5\n";
  }
  CHECK_THROWS_WITH(bench::load_kalibr_imu(dir / "bad.yaml"), Catch::Contains("bad.yaml:3:") &&
                                                                  Catch::Contains("gyroscope_noise_density"));
  {
    std::ofstream(dir / "typo.yaml") << "accelerometer_noise_density: 1e-3\naccelerometer_random_walk: 1e-4\n"
                                        "gyroscope_noise_density: 1e-4\ngyroscope_random_walk: 1e-5\nupdate_rat: 100\n";
  }
  CHECK_THROWS_WITH(bench::load_kalibr_imu(dir / "typo.yaml"), Catch::Contains("typo.yaml:5:1") &&
                                                                   Catch::Contains("update_rate"));
  // One sensor's pair (what `otsimu allan --text gyro` writes) loads and leaves the other alone;
  // half a pair names the missing key; a file with neither pair is refused.
  {
    std::ofstream(dir / "gyro_only.yaml") << "gyroscope_noise_density: 5.7e-4\ngyroscope_random_walk: 2e-6\n";
    std::ofstream(dir / "half.yaml") << "gyroscope_noise_density: 5.7e-4\n";
    std::ofstream(dir / "none.yaml") << "update_rate: 100\n";
  }
  sensors::ImuParams q;
  const double accel_before = q.accelerometer_noise_density;
  bench::apply_kalibr_imu(bench::load_kalibr_imu(dir / "gyro_only.yaml"), q);
  CHECK(q.gyroscope_noise_density == 5.7e-4);
  CHECK(q.accelerometer_noise_density == accel_before);
  CHECK_THROWS_WITH(bench::load_kalibr_imu(dir / "half.yaml"), Catch::Contains("half.yaml") &&
                                                                   Catch::Contains("gyroscope_random_walk"));
  CHECK_THROWS_WITH(bench::load_kalibr_imu(dir / "none.yaml"), Catch::Contains("none.yaml") &&
                                                                   Catch::Contains("gyroscope_noise_density"));
  // In a scenario: `imu2: {kalibr: imu.yaml}` relative to the scenario, explicit keys win.
  {
    std::ofstream(dir / "scenario.yaml") << "name: kalibr_test\nimu2:\n  kalibr: imu.yaml\n  gyroscope_random_walk: 3e-6\n";
  }
  const bench::Scenario s = bench::load_scenario(dir / "scenario.yaml").front();
  CHECK(s.imu2.gyroscope_noise_density == 1.87e-4);
  CHECK(s.imu2.gyroscope_random_walk == 3e-6);
  CHECK(s.imu2.rate_hz == 200.0);
  CHECK(s.imu1.gyroscope_noise_density == sensors::ImuParams{}.gyroscope_noise_density);
  {
    std::ofstream(dir / "missing.yaml") << "name: kalibr_missing\nimu:\n  kalibr: nowhere.yaml\n";
  }
  CHECK_THROWS_WITH(bench::load_scenario(dir / "missing.yaml"),
                    Catch::Contains("missing.yaml:3:11") && Catch::Contains("imu.kalibr") && Catch::Contains("nowhere.yaml"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("Kalibr: a name the file system refuses is a ConfigError at the key", "[allan][kalibr]") {
  // Found writing fuzz/fuzz_scenario (fuzz/regressions/ keeps the input): a `kalibr:` name longer
  // than a file name may be (ENAMETOOLONG) escaped load_scenario as std::filesystem::filesystem_error
  // instead of a ConfigError.
  const auto dir = std::filesystem::temp_directory_path() / "otsimu_kalibr_name_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream(dir / "long.yaml") << "name: kalibr_long\nimu2:\n  kalibr: " << std::string(300, 'a') << ".yaml\n";
  }
  CHECK_THROWS_AS(bench::load_scenario(dir / "long.yaml"), ConfigError);
  CHECK_THROWS_WITH(bench::load_scenario(dir / "long.yaml"),
                    Catch::Contains("long.yaml:3:11") && Catch::Contains("imu2.kalibr"));
  std::filesystem::remove_all(dir);
}
