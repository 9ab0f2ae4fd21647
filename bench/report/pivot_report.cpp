#include "bench/report/pivot_report.hpp"

#include <fmt/format.h>

#include <vector>


namespace otsimu::bench {

namespace {

Json mm_json(const Vec3& v_m) { return Json(std::vector<double>{v_m.x() * 1e3, v_m.y() * 1e3, v_m.z() * 1e3}); }

std::string mm_text(const Vec3& v_m, int prec = 3) {
  return fmt::format("({:.{}f}, {:.{}f}, {:.{}f})", v_m.x() * 1e3, prec, v_m.y() * 1e3, prec, v_m.z() * 1e3, prec);
}

}  // namespace

std::string pivot_text(const std::string& file, const characterisation::PivotResult& r) {
  std::string os;
  os += fmt::format("{}: {} poses\n", file, r.pose_count);
  os += fmt::format("  tip offset in the marker frame  {} mm  (+- {})\n", mm_text(r.p_MT_M), mm_text(r.sigma_p_MT_M));
  os += fmt::format("  pivot point in the OTS frame    {} mm  (+- {})\n", mm_text(r.p_OP_O), mm_text(r.sigma_p_OP_O));
  os += fmt::format("  RMS residual {:.3f} mm (3N components), largest |r_i| {:.3f} mm; tip length {:.3f} mm\n",
                    r.rms_residual_m * 1e3, r.max_residual_m * 1e3, r.p_MT_M.norm() * 1e3);
  os += fmt::format("  rotation spread {:.2f} / {:.2f} / {:.2f} deg (least {:.2f}), largest angle from the mean {:.2f} deg\n",
                    r.rotation_spread_singular_values[0] * kDegPerRad, r.rotation_spread_singular_values[1] * kDegPerRad,
                    r.rotation_spread_singular_values[2] * kDegPerRad, r.min_rotation_spread_rad * kDegPerRad,
                    r.max_angle_from_mean_rad * kDegPerRad);
  return os;
}

Json pivot_json(const std::string& file, const characterisation::PivotResult& r) {
  Json j = Json::object();
  j["file"] = file;
  j["poses"] = r.pose_count;
  j["tip_offset_mm"] = mm_json(r.p_MT_M);
  j["tip_offset_sigma_mm"] = mm_json(r.sigma_p_MT_M);
  j["pivot_point_mm"] = mm_json(r.p_OP_O);
  j["pivot_point_sigma_mm"] = mm_json(r.sigma_p_OP_O);
  j["rms_residual_mm"] = r.rms_residual_m * 1e3;
  j["max_residual_mm"] = r.max_residual_m * 1e3;
  j["rotation_spread_deg"] = Json(std::vector<double>{r.rotation_spread_singular_values[0] * kDegPerRad,
                                                                r.rotation_spread_singular_values[1] * kDegPerRad,
                                                                r.rotation_spread_singular_values[2] * kDegPerRad});
  j["max_angle_from_mean_deg"] = r.max_angle_from_mean_rad * kDegPerRad;
  j["rank"] = r.rank;
  j["rotation_spread_too_small"] = r.rotation_spread_too_small;
  return j;
}

// Numbers as an ostream with precision 9 writes them (%.9g).
std::string pivot_yaml(const std::string& file, const characterisation::PivotResult& r) {
  std::string y;
  y += fmt::format("# otsimu pivot {}\n", file);
  y += fmt::format("tip_offset_mm: [{:.9g}, {:.9g}, {:.9g}]\n", r.p_MT_M.x() * 1e3, r.p_MT_M.y() * 1e3, r.p_MT_M.z() * 1e3);
  y += fmt::format("pivot_point_mm: [{:.9g}, {:.9g}, {:.9g}]\n", r.p_OP_O.x() * 1e3, r.p_OP_O.y() * 1e3, r.p_OP_O.z() * 1e3);
  y += fmt::format("rms_residual_mm: {:.9g}\n", r.rms_residual_m * 1e3);
  y += fmt::format("poses: {}\n", r.pose_count);
  y += fmt::format("rotation_spread_too_small: {}\n", r.rotation_spread_too_small ? "true" : "false");
  return y;
}

}  // namespace otsimu::bench
