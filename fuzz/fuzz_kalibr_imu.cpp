// The Kalibr imu.yaml reader (bench/scenario/scenario.hpp: load_kalibr_imu). Documented errors:
// otsimu::ConfigError only.
#include "bench/scenario/scenario.hpp"
#include "bench/scenario/yaml_strict.hpp"
#include "fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace otsimu;
  static const std::filesystem::path file = fuzz::scratch_dir("kalibr_imu") / "imu.yaml";
  fuzz::write_scratch("kalibr_imu", "imu.yaml", fuzz::as_text(data, size));
  try {
    const bench::KalibrImu k = bench::load_kalibr_imu(file);
    if (!k.accelerometer_noise_density && !k.gyroscope_noise_density) fuzz::finding("no density pair accepted");
    if (k.accelerometer_noise_density.has_value() != k.accelerometer_random_walk.has_value() ||
        k.gyroscope_noise_density.has_value() != k.gyroscope_random_walk.has_value())
      fuzz::finding("half a density pair accepted");
    sensors::ImuParams p;
    bench::apply_kalibr_imu(k, p);
  } catch (const ConfigError&) {
  }
  return 0;
}
