#pragma once
// The calibration files of `otsimu replay` (bench/studies/replay.hpp): what the user's rig looked like
// before tracking. Apart from the replay itself so that they load without the filters, the
// runner and the simulator behind it (the fuzz build compiles only the loaders).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "bench/io/json.hpp"
#include "fusion/filter.hpp"
#include "fusion/name_value.hpp"
#include "fusion/types.hpp"

namespace otsimu::bench {

// The keys of a replay calibration file (scenarios/README.md, "Replay calibration"), as written:
// read by load_replay_calibration, written by `otsimu simulate` (calibration.yaml), echoed by replay.
struct ReplayCalibrationFile {
  std::optional<double> rest_s;          // start-up rest from t0 [s]
  std::optional<Quat> q_MI2_wxyz;        // [w, x, y, z], a unit quaternion
  std::optional<Quat> q_OI1_wxyz;
  std::optional<Vec3> accel_bias_I1_m_s2;
  std::optional<Vec3> accel_bias_I2_m_s2;
  std::optional<Vec3> tip_offset_mm;     // p_MT_M [mm], e.g. from `otsimu pivot`
  std::optional<bool> q_OI1_fully_observable;
  std::optional<double> ots_orientation_sigma_deg;
  std::optional<double> instrument_length_mm;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit(OTSIMU_NVP(rest_s).in(Range::at_least(0)));
    a->Visit(OTSIMU_NVP(q_MI2_wxyz));
    a->Visit(OTSIMU_NVP(q_OI1_wxyz));
    a->Visit(OTSIMU_NVP(accel_bias_I1_m_s2));
    a->Visit(OTSIMU_NVP(accel_bias_I2_m_s2));
    a->Visit(OTSIMU_NVP(tip_offset_mm));
    a->Visit(OTSIMU_NVP(q_OI1_fully_observable));
    a->Visit(OTSIMU_NVP(ots_orientation_sigma_deg).in(Range::positive()));
    a->Visit(OTSIMU_NVP(instrument_length_mm).in(Range::positive()));
  }
};

// What the user's rig looked like before tracking: the calibration the filters are given and
// the start-up rest. From a small YAML file (keys in scenarios/README.md, "Replay calibration"),
// or `otsimu calibrate SCENARIO`'s calibration.json (its `estimate` mapping), or defaults.
struct ReplayCalibration {
  FusionCalibration fusion;           // gyro_bias_I2 is measured over the rest by replay()
  std::optional<double> rest_s;       // start-up rest from t0 [s]
  std::optional<double> ots_orientation_sigma_deg;  // the filters' OTS noise, 1 sigma per axis
  std::optional<double> instrument_length_mm;
  bool tip_given = false;             // fusion.p_MT_M came from the file (e.g. `otsimu pivot`)
  std::string source = "defaults";    // the file, or "defaults"
  std::vector<std::string> defaulted;  // keys not given (identity / zero used)
};
// Throws ConfigError (file:line:column: key: message).
ReplayCalibration load_replay_calibration(const std::filesystem::path& file);
// The calibration keys of that file for `c` (q_MI2_wxyz, q_OI1_wxyz, accel_bias_I*_m_s2,
// tip_offset_mm), numbers that read back exactly; load_replay_calibration's inverse for them.
ReplayCalibrationFile replay_calibration_file(const FusionCalibration& c);
// The same as JSON (for the reports).
Json replay_calibration_keys(const FusionCalibration& c);
// The file as YAML (ReplayCalibrationFile::Serialize), numbers that read back exactly.
std::string replay_calibration_yaml(const ReplayCalibrationFile& f);
// The tip offset of `otsimu pivot --out DIR`'s pivot.yaml (tip_offset_mm) [m].
Vec3 load_pivot_tip(const std::filesystem::path& file);

}  // namespace otsimu::bench
