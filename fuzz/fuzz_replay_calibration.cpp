// The calibration files of `otsimu replay` (bench/studies/replay.hpp): load_replay_calibration (the
// replay calibration YAML, or calibrate's calibration.json) and load_pivot_tip (pivot.yaml).
// Documented errors: otsimu::ConfigError only.
#include <cmath>

#include "bench/studies/replay.hpp"
#include "bench/scenario/yaml_strict.hpp"
#include "fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace otsimu;
  const std::filesystem::path file = fuzz::write_scratch("replay_calibration", "calibration.yaml", fuzz::as_text(data, size));
  try {
    const bench::ReplayCalibration c = bench::load_replay_calibration(file);
    if (std::abs(c.fusion.q_MI2.norm() - 1.0) > 1e-6 || std::abs(c.fusion.q_OI1.norm() - 1.0) > 1e-6)
      fuzz::finding("a calibration quaternion that is not unit");
    if (!c.fusion.accel_bias_I1.allFinite() || !c.fusion.accel_bias_I2.allFinite() || !c.fusion.p_MT_M.allFinite())
      fuzz::finding("a calibration vector that is not finite");
    (void)json_compact(bench::replay_calibration_keys(c.fusion));
  } catch (const ConfigError&) {
  }
  try {
    const Vec3 tip = bench::load_pivot_tip(file);
    if (!tip.allFinite()) fuzz::finding("a tip offset that is not finite");
  } catch (const ConfigError&) {
  }
  return 0;
}
