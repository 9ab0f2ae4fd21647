#include "bench/studies/replay_calibration.hpp"

#include <cmath>
#include <string>
#include <vector>

#include "bench/scenario/archive.hpp"
#include "bench/scenario/yaml_strict.hpp"

namespace otsimu::bench {

ReplayCalibration load_replay_calibration(const std::filesystem::path& file) {
  const YamlReader top = YamlReader::from_file(file);
  ReplayCalibration c;
  c.source = file.string();
  // `otsimu calibrate SCENARIO`'s calibration.json (JSON is YAML): the same keys in `estimate`,
  // the rest of that file (tables, the scenario echo) is not read.
  const bool from_calibrate = top.has("estimate");
  const YamlReader r = from_calibrate ? top.child("estimate") : top;
  ReplayCalibrationFile f;
  YamlReadArchive a(r, nullptr);
  f.Serialize(&a);
  const auto note = [&](std::string_view key, bool given) {
    if (!given) c.defaulted.emplace_back(key);
  };
  note("q_MI2_wxyz", f.q_MI2_wxyz.has_value());
  note("q_OI1_wxyz", f.q_OI1_wxyz.has_value());
  note("accel_bias_I1_m_s2", f.accel_bias_I1_m_s2.has_value());
  note("accel_bias_I2_m_s2", f.accel_bias_I2_m_s2.has_value());
  c.fusion.q_MI2 = f.q_MI2_wxyz.value_or(c.fusion.q_MI2);
  c.fusion.q_OI1 = f.q_OI1_wxyz.value_or(c.fusion.q_OI1);
  c.fusion.accel_bias_I1 = f.accel_bias_I1_m_s2.value_or(c.fusion.accel_bias_I1);
  c.fusion.accel_bias_I2 = f.accel_bias_I2_m_s2.value_or(c.fusion.accel_bias_I2);
  if (from_calibrate) {
    if (f.q_OI1_fully_observable) c.fusion.q_OI1_known = *f.q_OI1_fully_observable;
    return c;
  }
  c.fusion.q_OI1_known = f.q_OI1_fully_observable.value_or(c.fusion.q_OI1_known);
  c.tip_given = f.tip_offset_mm.has_value();
  if (f.tip_offset_mm) c.fusion.p_MT_M = *f.tip_offset_mm * 1e-3;
  if (c.tip_given && c.fusion.p_MT_M.norm() < 1e-6) r.fail_at("tip_offset_mm", "must not be zero");
  c.rest_s = f.rest_s;
  c.ots_orientation_sigma_deg = f.ots_orientation_sigma_deg;
  c.instrument_length_mm = f.instrument_length_mm;
  r.finish();
  return c;
}

ReplayCalibrationFile replay_calibration_file(const FusionCalibration& cal) {
  ReplayCalibrationFile f;
  f.q_MI2_wxyz = cal.q_MI2;
  f.q_OI1_wxyz = cal.q_OI1;
  f.accel_bias_I1_m_s2 = cal.accel_bias_I1;
  f.accel_bias_I2_m_s2 = cal.accel_bias_I2;
  f.tip_offset_mm = cal.p_MT_M * 1e3;
  return f;
}

Json replay_calibration_keys(const FusionCalibration& cal) {
  ReplayCalibrationFile f = replay_calibration_file(cal);
  Json c = Json::object();
  JsonWriteArchive a(&c);
  f.Serialize(&a);
  return c;
}

std::string replay_calibration_yaml(const ReplayCalibrationFile& file) {
  ReplayCalibrationFile f = file;
  YamlWriteArchive a;
  f.Serialize(&a);
  return a.str();
}

Vec3 load_pivot_tip(const std::filesystem::path& file) {
  const YamlReader r = YamlReader::from_file(file);
  // Only the tip is read; the other figures of pivot.yaml are for people.
  const Vec3 tip_mm = r.require<Vec3>("tip_offset_mm");
  if (tip_mm.norm() < 1e-3) r.fail_at("tip_offset_mm", "must not be zero");
  return tip_mm * 1e-3;
}

}  // namespace otsimu::bench
