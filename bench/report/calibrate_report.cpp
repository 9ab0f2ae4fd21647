#include "bench/report/calibrate_report.hpp"

#include <fmt/format.h>

#include <vector>

namespace otsimu::bench {
namespace {

Json vec_json(const Vec3& v) { return Json(std::vector<double>{v.x(), v.y(), v.z()}); }
Json quat_json(const Quat& q) { return Json(std::vector<double>{q.w(), q.x(), q.y(), q.z()}); }

}  // namespace

Json recording_calibration_json(const RecordingCalibration& c) {
  const calib::StaticDetectorOptions& dopt = c.detector;
  const calib::SphereFit& sphere = c.sphere;
  Json j = Json::object();
  j["accel_file"] = c.accel_file;
  j["units"] = "as in the file";
  j["static_intervals"] = c.static_intervals;
  j["detector"] = Json::object();
  j["detector"]["init_rest_s"] = dopt.init_rest_s;
  j["detector"]["window_samples"] = dopt.window_samples;
  j["detector"]["threshold_multiplier"] = dopt.threshold_multiplier;
  Json sj = Json::object();
  sj["bias"] = vec_json(sphere.bias);
  sj["bias_sigma"] = vec_json(sphere.cov_bias.diagonal().cwiseSqrt());
  sj["radius"] = sphere.radius;
  sj["rms_before"] = sphere.rms_before;
  sj["rms_after"] = sphere.rms_after;
  j["sphere"] = sj;
  if (c.ellipsoid) {
    const calib::EllipsoidFit& e = *c.ellipsoid;
    Json ej = Json::object();
    ej["bias"] = vec_json(e.bias);
    ej["bias_sigma"] = vec_json(e.cov_bias.diagonal().cwiseSqrt());
    ej["scale"] = vec_json(e.scale);
    ej["misalignment_rad"] = vec_json(e.misalignment);
    ej["rms_after"] = e.rms_after;
    j["ellipsoid"] = ej;
    j["sphere_minus_ellipsoid_bias"] = vec_json(sphere.bias - e.bias);
  }
  if (c.gyro_bias) {
    j["gyro_bias"] = vec_json(c.gyro_bias->bias);
    j["gyro_bias_std_error"] = vec_json(c.gyro_bias->std_error);
  }
  return j;
}

std::string recording_calibration_text(const RecordingCalibration& c) {
  const calib::SphereFit& sphere = c.sphere;
  // The rest and threshold as an ostream writes them (%g).
  std::string os = fmt::format("{}: {} static intervals (rest {:g} s, threshold x{:g})\n", c.accel_file,
                               c.static_intervals, c.detector.init_rest_s, c.detector.threshold_multiplier);
  os += fmt::format("  sphere (Eq. 1)  bias {:.2f} {:.2f} {:.2f}  radius {:.2f}  RMS |a|-r {:.3f} -> {:.3f}\n",
                    sphere.bias.x(), sphere.bias.y(), sphere.bias.z(), sphere.radius, sphere.rms_before, sphere.rms_after);
  if (c.ellipsoid) {
    const calib::EllipsoidFit& e = *c.ellipsoid;
    os += fmt::format("  ellipsoid      bias {:.2f} {:.2f} {:.2f}  RMS after {:.3f}  (sphere - ellipsoid: {:.1f} {:.1f} {:.1f})\n",
                      e.bias.x(), e.bias.y(), e.bias.z(), e.rms_after, sphere.bias.x() - e.bias.x(),
                      sphere.bias.y() - e.bias.y(), sphere.bias.z() - e.bias.z());
  }
  if (c.gyro_bias) {
    const calib::GyroBias& gb = *c.gyro_bias;
    os += fmt::format("  gyro bias at rest {:.2f} {:.2f} {:.2f} (+- {:.2f} {:.2f} {:.2f})\n", gb.bias.x(), gb.bias.y(),
                      gb.bias.z(), gb.std_error.x(), gb.std_error.y(), gb.std_error.z());
  }
  return os;
}

Json scenario_calibration_json(const CalibrationVariantResult& r, std::uint64_t run) {
  const Scenario& s = r.scenario;
  const CalibrationOutcome& c = r.runs.front();
  Json j = calibration_json(r);
  Json est = Json::object();
  est["accel_bias_I1_m_s2"] = vec_json(c.fusion.accel_bias_I1);
  est["accel_bias_I2_m_s2"] = vec_json(c.fusion.accel_bias_I2);
  est["accel_bias_error_I1_m_s2"] = vec_json(c.accel_bias_error_I1);
  est["accel_bias_error_I2_m_s2"] = vec_json(c.accel_bias_error_I2);
  est["model"] = s.calibration.model == CalibrationSpec::AccelModel::kEllipsoid ? "ellipsoid" : "sphere";
  est["q_MI2_wxyz"] = quat_json(c.fusion.q_MI2);
  est["q_MI2_error_deg"] = c.q_MI2_error_deg;
  est["q_OI1_wxyz"] = quat_json(c.fusion.q_OI1);
  est["q_OI1_error_deg"] = c.q_OI1_error_deg;
  est["q_OI1_fully_observable"] = c.fusion.q_OI1_known;
  if (c.alignment) {
    est["gravity_dir_O"] = vec_json(c.alignment->gravity_dir_O);
    est["cov_MI2_rad2_diag"] = vec_json(c.alignment->cov_MI2.diagonal());
    est["residual_mean_g0"] = vec_json(c.alignment->residual_mean_g0);
    est["residual_rms_g0"] = vec_json(c.alignment->residual_rms_g0);
  }
  j["estimate"] = est;
  j["run"] = run;
  return j;
}

}  // namespace otsimu::bench
