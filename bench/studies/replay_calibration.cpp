#include "bench/studies/replay_calibration.hpp"

#include <cmath>
#include <string>
#include <vector>

#include "bench/scenario/yaml_strict.hpp"

namespace otsimu::bench {
namespace {

Vec3 vec3_from(const YamlReader& r, std::string_view key, const Vec3& fallback, double scale = 1.0) {
  const auto v = r.maybe<Vec3>(key);
  return v ? Vec3(*v * scale) : fallback;
}

std::optional<Quat> quat_from(const YamlReader& r, std::string_view key) {
  const auto v = r.maybe<std::vector<double>>(key);
  if (!v) return std::nullopt;
  if (v->size() != 4) r.fail_at(key, "expected 4 numbers [w, x, y, z], got " + std::to_string(v->size()));
  const Quat q((*v)[0], (*v)[1], (*v)[2], (*v)[3]);
  if (!(std::abs(q.norm() - 1.0) <= 1e-3))
    r.fail_at(key, "not a unit quaternion (norm " + std::to_string(q.norm()) + ")");
  return q.normalized();
}

Json vec_json(const Vec3& v) { return Json(std::vector<double>{v.x(), v.y(), v.z()}); }
Json quat_json(const Quat& q) { return Json(std::vector<double>{q.w(), q.x(), q.y(), q.z()}); }

}  // namespace

ReplayCalibration load_replay_calibration(const std::filesystem::path& file) {
  const YamlReader top = YamlReader::from_file(file);
  ReplayCalibration c;
  c.source = file.string();
  // `otsimu calibrate SCENARIO`'s calibration.json (JSON is YAML): the same keys in `estimate`,
  // the rest of that file (tables, the scenario echo) is not read.
  const bool from_calibrate = top.has("estimate");
  const YamlReader r = from_calibrate ? top.child("estimate") : top;
  const auto note = [&](std::string_view key, bool given) {
    if (!given) c.defaulted.emplace_back(key);
  };
  if (auto q = quat_from(r, "q_MI2_wxyz")) c.fusion.q_MI2 = *q;
  else note("q_MI2_wxyz", false);
  if (auto q = quat_from(r, "q_OI1_wxyz")) c.fusion.q_OI1 = *q;
  else note("q_OI1_wxyz", false);
  note("accel_bias_I1_m_s2", r.has("accel_bias_I1_m_s2"));
  note("accel_bias_I2_m_s2", r.has("accel_bias_I2_m_s2"));
  c.fusion.accel_bias_I1 = vec3_from(r, "accel_bias_I1_m_s2", Vec3::Zero());
  c.fusion.accel_bias_I2 = vec3_from(r, "accel_bias_I2_m_s2", Vec3::Zero());
  if (from_calibrate) {
    if (const auto known = r.maybe<bool>("q_OI1_fully_observable")) c.fusion.q_OI1_known = *known;
    return c;
  }
  c.fusion.q_OI1_known = r.get<bool>("q_OI1_fully_observable", true);
  c.tip_given = r.has("tip_offset_mm");
  c.fusion.p_MT_M = vec3_from(r, "tip_offset_mm", c.fusion.p_MT_M, 1e-3);
  if (c.tip_given && c.fusion.p_MT_M.norm() < 1e-6) r.fail_at("tip_offset_mm", "must not be zero");
  c.rest_s = r.maybe<double>("rest_s", Range::at_least(0));
  c.ots_orientation_sigma_deg = r.maybe<double>("ots_orientation_sigma_deg", Range::positive());
  c.instrument_length_mm = r.maybe<double>("instrument_length_mm", Range::positive());
  r.finish();
  return c;
}

Json replay_calibration_keys(const FusionCalibration& cal) {
  Json c = Json::object();
  c["q_MI2_wxyz"] = quat_json(cal.q_MI2);
  c["q_OI1_wxyz"] = quat_json(cal.q_OI1);
  c["accel_bias_I1_m_s2"] = vec_json(cal.accel_bias_I1);
  c["accel_bias_I2_m_s2"] = vec_json(cal.accel_bias_I2);
  c["tip_offset_mm"] = vec_json(cal.p_MT_M * 1e3);
  return c;
}

Vec3 load_pivot_tip(const std::filesystem::path& file) {
  const YamlReader r = YamlReader::from_file(file);
  // Only the tip is read; the other figures of pivot.yaml are for people.
  const Vec3 tip_mm = r.require<Vec3>("tip_offset_mm");
  if (tip_mm.norm() < 1e-3) r.fail_at("tip_offset_mm", "must not be zero");
  return tip_mm * 1e-3;
}

}  // namespace otsimu::bench
