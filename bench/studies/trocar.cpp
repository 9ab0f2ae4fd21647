#include "bench/studies/trocar.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "bench/eval/runner.hpp"
#include "bench/scenario/archive.hpp"
#include "bench/scenario/yaml_strict.hpp"
#include "fusion/characterisation/pivot.hpp"
#include "fusion/characterisation/port_estimate.hpp"
#include "fusion/filters/eskf.hpp"
#include "fusion/filters/eskf_position.hpp"
#include "fusion/so3.hpp"
#include "sim/mis_scene.hpp"
#include "sim/sensors/ots_model.hpp"
#include "sim/sensors/stream.hpp"
#include "sim/world.hpp"

namespace otsimu::bench {

// The error of the gravity direction IMU1's accelerometer gives (Eq. 1-2) when its scale and
// misalignment errors are not calibrated, across gravity: with n = R_OI1^T gravity_dir_O in IMU1's
// axes, the reading (I + S)(I + M) g0 n errs by (S + M) g0 n, whose axis i has the variance
// d_i = s_i^2 n_i^2 + m^2 (1 - n_i^2) (independent entries, fixed parts counted as spread); the
// direction's error is its part across n over g0: P (R_OI1 diag(d) R_OI1^T) P, P = I - n_O n_O^T.
namespace {

// A triad's misalignment as a spread per off-diagonal entry [rad^2]: the fixed part (the
// misalignment matrix with the non-orthogonality's symmetric entries) counted with the per-run draw.
double misalignment_variance(const sensors::TriadErrors& e) {
  return e.fixed_misalignment().squaredNorm() / 6.0 + e.misalignment_sigma_rad * e.misalignment_sigma_rad;
}

}  // namespace

Mat3 gravity_dir_covariance(const sensors::TriadErrors& accel, const Quat& q_OI1, const Vec3& gravity_dir_O) {
  const Mat3 R_OI1 = q_OI1.toRotationMatrix();
  const Vec3 n_O = gravity_dir_O.normalized(), n = R_OI1.transpose() * n_O;
  const double m2 = misalignment_variance(accel);
  Vec3 d;
  for (int i = 0; i < 3; ++i) {
    const double s2 = accel.scale_factor[i] * accel.scale_factor[i] + accel.scale_factor_sigma[i] * accel.scale_factor_sigma[i];
    d[i] = s2 * n[i] * n[i] + m2 * (1.0 - n[i] * n[i]);
  }
  const Mat3 P = Mat3::Identity() - n_O * n_O.transpose();
  return P * R_OI1 * d.asDiagonal() * R_OI1.transpose() * P;
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The OTS keys as the bench reads them, and the scene's one occlusion window when it is scheduled
// (the hand hides the marker by line of sight instead).
sensors::OtsParams trocar_ots_params(const TrocarScenario& s) {
  sensors::OtsParams p = ots_params(s.ots);
  if (s.occluder == TrocarScenario::Occluder::kScheduled) p.occlusion.windows.push_back({s.visible_s, s.visible_s + s.occluded_s});
  return p;
}

// What the filters are told: the sensors' densities, the OTS noise at the scene's start pose.
FilterConfig trocar_filter_config(const TrocarScenario& s, const sensors::MisScene& scene) {
  FilterConfig c;
  c.noise.gyroscope_noise_density = s.imu.gyroscope_noise_density;
  c.noise.gyroscope_random_walk = std::max(bias_drift_density(s.imu.gyroscope_random_walk, s.imu.gyro), 1e-7);
  c.noise.accelerometer_noise_density = s.imu.accelerometer_noise_density;
  c.noise.accelerometer_random_walk = std::max(bias_drift_density(s.imu.accelerometer_random_walk, s.imu.accel), 1e-6);
  const sensors::MisState st = sensors::mis_state(scene, 0.0);
  const sensors::OtsCovariance cov =
      sensors::predicted_covariance(trocar_ots_params(s), scene.rig, Quat(st.R_OM), st.p_OM_O);
  c.noise.ots_orientation_sigma_rad = std::sqrt(cov.theta_O.trace() / 3.0);
  c.noise.ots_position_sigma_m = std::sqrt(cov.p_O.trace() / 3.0);
  c.initial_gyro_bias_sigma_rad_s = 0.05 * kRadPerDeg;  // the start-up rest's estimate, drifting since
  return c;
}

EskfPositionOptions trocar_filter_options(const TrocarScenario& s, const sensors::MisScene& scene, bool constrained) {
  EskfPositionOptions o;
  o.p_MI2_M = scene.p_MI2_M;
  o.shaft_dir_M = Vec3(0, 0, -1);
  o.gravity_dir_O = scene.rig.gravity_dir_O;
  o.initial_accel_bias_sigma_m_s2 = s.filter.initial_accel_bias_sigma_m_s2;
  // The IMU's scale and misalignment errors as the datasheet states them (fixed part and spread).
  const auto scale = [](const sensors::TriadErrors& e) {
    return std::sqrt(e.scale_factor.squaredNorm() / 3.0 + e.scale_factor_sigma.squaredNorm() / 3.0);
  };
  const auto mis = [](const sensors::TriadErrors& e) { return std::sqrt(misalignment_variance(e)); };
  o.accel_scale_sigma = scale(s.imu.accel);
  o.accel_misalignment_sigma_rad = mis(s.imu.accel);
  o.gyro_scale_sigma = scale(s.imu.gyro);
  o.gyro_misalignment_sigma_rad = mis(s.imu.gyro);
  o.gravity_dir_cov_O = gravity_dir_covariance(s.imu.accel, scene.q_OI1, scene.rig.gravity_dir_O);
  PortConstraintOptions& c = o.constraint;
  c.enabled = constrained;
  c.interval_s = s.filter.interval_s;
  c.model_sigma_m = s.filter.model_sigma_mm * 1e-3;
  const double amp = s.scene.breathing_amplitude_mm * 1e-3;
  c.port_motion_sigma_m = s.filter.port_motion_sigma_mm >= 0 ? s.filter.port_motion_sigma_mm * 1e-3 : amp / std::sqrt(2.0);
  if (s.filter.port_motion_periodic && amp > 0) {
    c.port_motion_period_s = s.scene.breathing_period_s;
    c.periodic_residual_sigma_m = s.filter.periodic_residual_sigma_mm * 1e-3;
  }
  if (s.filter.port_motion_along_breathing) c.port_motion_dir_O = s.scene.breathing_dir.normalized();
  c.port_motion_tau_s = s.filter.port_motion_tau_s > 0 ? s.filter.port_motion_tau_s : s.scene.breathing_period_s / (2.0 * kPi);
  return o;
}

double tip_nees(const Vec3& e, const Mat3& P) {
  const Eigen::LLT<Mat3> llt(P);
  if (llt.info() != Eigen::Success) return kNaN;
  return e.dot(llt.solve(e));
}

}  // namespace

TrocarScenario load_trocar_scenario(const std::filesystem::path& file, Json* effective) {
  const YamlReader r = YamlReader::from_file(file);
  TrocarScenario s;
  Json echo = Json::object();
  YamlReadArchive a(r, &echo);
  s.Serialize(&a);
  r.finish();
  s.scene.breathing_dir.normalize();
  if (effective) *effective = echo;
  return s;
}

sensors::MisScene mis_scene(const TrocarScenario& s) {
  const TrocarSceneSpec& c = s.scene;
  sensors::MisScene m;
  m.port_O = c.port_mm * 1e-3;
  m.breathing_dir_O = c.breathing_dir.normalized();
  m.breathing = {c.breathing_amplitude_mm * 1e-3, c.breathing_period_s, 0.0};
  m.pivot_a = {c.pivot_amplitude_deg * kRadPerDeg, c.pivot_a_period_s, 0.0};
  m.pivot_b = {c.pivot_amplitude_deg * kRadPerDeg, c.pivot_b_period_s, 1.0};
  m.roll = {c.roll_amplitude_deg * kRadPerDeg, c.roll_period_s, 0.5};
  m.insertion_min_m = c.insertion_min_mm * 1e-3;
  m.insertion_max_m = c.insertion_max_mm * 1e-3;
  m.insertion_period_s = c.insertion_period_s;
  m.shaft_length_m = c.shaft_length_mm * 1e-3;
  m.rig.p_MT_M = Vec3(0, 0, -m.shaft_length_m);
  m.validate();
  return m;
}

std::vector<sim::HandWaypoint> trocar_hand(const TrocarScenario& s, const sim::Testbed& mis) {
  if (s.occluder != TrocarScenario::Occluder::kHand) return {};
  sim::MisHandPass pass;
  pass.t_in_s = s.visible_s;
  pass.t_out_s = s.visible_s + s.occluded_s;
  return sim::mis_hand_waypoints(mis_scene(s), pass, mis.model_ots_pose(), 10'000'000, mis.hand_park_position_W());
}

TruthTrajectory trocar_truth(const TrocarScenario& s) {
  const sensors::MisScene scene = mis_scene(s);
  TruthTrajectory truth = sensors::make_mis_trajectory(scene, s.visible_s + s.occluded_s + 0.1);
  if (s.occluder == TrocarScenario::Occluder::kHand) {
    sim::World world = sim::World::load(sim::default_mis_model_path());
    sim::Testbed mis(world);
    sim::mark_mis_line_of_sight(truth, scene, mis, trocar_hand(s, mis), 5'000'000);
  }
  return truth;
}

TrocarRun run_trocar_once(const TrocarScenario& s, const TruthTrajectory& truth, std::uint64_t run,
                          std::vector<TrocarState>* states) {
  const sensors::MisScene scene = mis_scene(s);
  sensors::SensorSuiteParams params;
  params.imu1 = s.imu;
  params.imu2 = s.imu;
  params.ots = trocar_ots_params(s);
  const sensors::SensorRun sr = sensors::simulate_sensors(truth, params, s.seed, run);

  // The calibration the filters get: Eq. (1)-(2) as if exact for R_MI2, R_OI1 and IMU1's
  // accelerometer bias (gravity in O), IMU2's gyro bias from a start-up rest; IMU2's accelerometer
  // bias unknown (learnt while the marker is seen).
  FusionCalibration cal;
  cal.q_MI2 = scene.rig.q_MI2;
  cal.q_OI1 = scene.q_OI1;
  cal.accel_bias_I1 = sr.imu1_turn_on.accel_bias;
  cal.gyro_bias_I2 = sr.imu2_turn_on.gyro_bias;
  cal.p_MT_M = scene.rig.p_MT_M;
  const FilterConfig cfg = trocar_filter_config(s, scene);
  EskfPositionFilter con(cfg, trocar_filter_options(s, scene, true), cal);
  EskfPositionFilter dint(cfg, trocar_filter_options(s, scene, false), cal);
  EskfFilter eskf(cfg, cal);

  TrocarRun out;
  out.run = run;
  const TimeNs t_occ = s_to_ns(s.visible_s), t_end = s_to_ns(s.visible_s + s.occluded_s);
  const Vec3 u_M(0, 0, -1), t_M = scene.rig.p_MT_M;
  OtsSample last_visible;
  bool have_visible = false, frozen = false, last_seen = false;
  TimeNs t_frozen = 0;
  Vec3 c_frozen = Vec3::Zero();
  double depth_last = 0.0;
  Quat q_end_con = Quat::Identity(), q_end_eskf = Quat::Identity();
  const auto record = [&](const ImuSample& imu) {
    const TruthSample& tr = truth.samples[static_cast<std::size_t>(std::clamp<TimeNs>(
        imu.t_ns / truth.dt_ns, 0, static_cast<TimeNs>(truth.samples.size()) - 1))];
    for (int m = 0; m < 2; ++m) {
      const EskfPositionFilter& f = m == 0 ? con : dint;
      const Vec3 e = f.estimate().p_OT_O - tr.p_OT_O;
      const Mat3 P = f.position_estimate().cov_tip;
      out.methods[m].err_m.push_back(e.norm());
      out.methods[m].sigma_m.push_back(std::sqrt(P.trace()));
      out.methods[m].nees.push_back(tip_nees(e, P));
    }
    const FilterEstimate fe = eskf.estimate();
    const Vec3 tip = c_frozen + (fe.q_OM * u_M) * depth_last;
    out.methods[2].err_m.push_back(frozen ? (tip - tr.p_OT_O).norm() : kNaN);
    out.methods[2].sigma_m.push_back(kNaN);
    out.methods[2].nees.push_back(kNaN);
    q_end_con = con.estimate().q_OM;
    q_end_eskf = fe.q_OM;
  };
  sensors::for_each_in_arrival_order(
      sr.stream,
      [&](const ImuSample& imu) {
        con.predict(imu);
        dint.predict(imu);
        eskf.predict(imu);
        if (imu.imu == ImuId::I2 && imu.t_ns > t_occ && imu.t_ns <= t_end) record(imu);
        if (states && imu.imu == ImuId::I2) {
          const FilterEstimate e = con.estimate();
          const PositionEstimate pe = con.position_estimate();
          states->push_back({imu.t_ns, e.q_OM, e.p_OT_O, pe.port_set, pe.port_O, last_seen});
        }
      },
      [&](const OtsSample& ots) {
        const bool port_was_set = con.port_set();
        con.update(ots);
        dint.update(ots);
        eskf.update(ots);
        if (!port_was_set && con.port_set()) {
          // The constrained filter's port when it is set (the first hidden frame), against the
          // true port at the filter's time (it moves when the patient breathes).
          const PositionEstimate pe = con.position_estimate();
          const Vec3 e = pe.port_O - sensors::mis_state(scene, ns_to_s(con.estimate().t_ns)).port_O;
          out.port_err_m = e.norm();
          out.port_sigma_m = std::sqrt(pe.cov_port.trace());
          out.port_nees = tip_nees(e, pe.cov_port);
        }
        last_seen = ots.visible;
        const bool in_window = ots.t_ns >= t_occ && ots.t_ns < t_end;
        out.window_frames += in_window;
        out.window_hidden += in_window && !ots.visible;
        out.outside_hidden += !in_window && have_visible && !ots.visible;
        if (ots.visible) {
          last_visible = ots;
          have_visible = true;
        } else if (!frozen && have_visible && ots.t_ns >= t_occ) {
          // Depth frozen at the last visible frame: tip = port + d * depth_last, the port the
          // least squares of the shaft lines seen (the constrained filter's own).
          c_frozen = con.port_estimate().port();
          const Quat q = last_visible.q_OM.normalized();
          depth_last = (last_visible.p_OM_O + q * t_M - c_frozen).dot(q * u_M);
          t_frozen = last_visible.t_ns;
          frozen = true;
        }
      });
  const TruthSample& tr_end = truth.samples[static_cast<std::size_t>(
      std::min<TimeNs>(t_end / truth.dt_ns, static_cast<TimeNs>(truth.samples.size()) - 1))];
  out.methods[0].orientation_err_end_deg = so3::angle_between(q_end_con, tr_end.q_OM) * kDegPerRad;
  out.methods[1].orientation_err_end_deg = so3::angle_between(dint.estimate().q_OM, tr_end.q_OM) * kDegPerRad;
  out.methods[2].orientation_err_end_deg = so3::angle_between(q_end_eskf, tr_end.q_OM) * kDegPerRad;
  const double depth_end = sensors::mis_state(scene, ns_to_s(t_end)).depth_m;
  out.depth_change_m = std::abs(depth_end - sensors::mis_state(scene, ns_to_s(t_frozen)).depth_m);
  return out;
}

TrocarStudy run_trocar(const TrocarScenario& s, int runs, int threads, const std::function<void(int, int)>& progress,
                       const std::function<bool()>& stop) {
  TrocarStudy study;
  study.scenario = s;
  const TruthTrajectory truth = trocar_truth(s);
  study.runs.resize(static_cast<std::size_t>(runs));
  parallel_runs(
      runs, threads,
      [&](int i) { study.runs[static_cast<std::size_t>(i)] = run_trocar_once(s, truth, static_cast<std::uint64_t>(i)); },
      progress, stop);
  std::size_t n = std::numeric_limits<std::size_t>::max();
  for (const TrocarRun& r : study.runs) n = std::min(n, r.methods[0].err_m.size());
  if (study.runs.empty()) n = 0;
  for (TrocarRun& r : study.runs)
    for (TrocarTrace& m : r.methods) {
      m.err_m.resize(n);
      m.sigma_m.resize(n);
      m.nees.resize(n);
    }
  const double dt = 1.0 / s.imu.rate_hz;
  for (std::size_t k = 0; k < n; ++k) study.t_s.push_back(static_cast<double>(k + 1) * dt);
  return study;
}

PivotReplay replay_pivot_constraint(const std::vector<OtsSample>& poses, double visible_s, double hidden_s,
                                    std::string source) {
  PivotReplay r;
  r.source = std::move(source);
  r.visible_s = visible_s;
  r.hidden_s = hidden_s;
  std::vector<OtsSample> all, visible, hidden;
  for (const OtsSample& p : poses)
    if (p.visible) all.push_back(p);
  if (all.empty()) return r;
  const TimeNs t0 = all.front().t_ns;
  const double cycle = visible_s + hidden_s;
  double last_window = -1.0;
  for (const OtsSample& p : all) {
    const double t = ns_to_s(p.t_ns - t0) - visible_s;
    const bool in_window = t >= 0.0 && std::fmod(t, cycle) < hidden_s;
    if (in_window) {
      const double w = std::floor(t / cycle);
      if (w != last_window) ++r.windows;
      last_window = w;
    }
    (in_window ? hidden : visible).push_back(p);
  }
  r.poses = all.size();
  r.hidden_poses = hidden.size();
  r.full_rms_residual_m = characterisation::pivot_calibrate(all).rms_residual_m;
  const characterisation::PivotResult fit = characterisation::pivot_calibrate(visible);
  r.visible_rms_residual_m = fit.rms_residual_m;
  r.p_MT_M = fit.p_MT_M;
  r.p_OP_O = fit.p_OP_O;
  std::vector<double> e3;
  double sum2 = 0.0;
  for (const OtsSample& p : hidden) {
    const Vec3 tip = p.p_OM_O + p.q_OM.normalized() * fit.p_MT_M;
    const double e = (tip - fit.p_OP_O).norm();
    e3.push_back(e);
    sum2 += e * e;
  }
  if (!e3.empty()) {
    const double n = static_cast<double>(e3.size());
    r.hidden_rms_3d_m = std::sqrt(sum2 / n);
    r.hidden_rms_component_m = std::sqrt(sum2 / (3.0 * n));
    std::sort(e3.begin(), e3.end());
    r.hidden_p95_3d_m = e3[static_cast<std::size_t>(std::min(n - 1.0, std::ceil(0.95 * n) - 1.0))];
    r.hidden_max_3d_m = e3.back();
  }
  return r;
}

}  // namespace otsimu::bench
