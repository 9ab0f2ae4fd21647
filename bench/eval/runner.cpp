#include "bench/eval/runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <future>
#include <mutex>
#include <thread>

#include <Eigen/Eigenvalues>

#include "bench/io/json.hpp"
#include "bench/eval/metrics.hpp"
#include "fusion/calibration/static_detection.hpp"
#include "fusion/filters/filters.hpp"
#include "fusion/so3.hpp"
#include "sim/ots_pose.hpp"
#include "sim/recorded_truth.hpp"
#include "sim/sensors/ots_model.hpp"
#include "sim/testbed.hpp"
#include "sim/truth_recorder.hpp"
#include "sim/world.hpp"

namespace otsimu::bench {
namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

sim::AxisMotion platter_motion(const MotionSpec& m) {
  switch (m.type) {
    case MotionSpec::Type::kStatic: return sim::Hold{0.0};
    case MotionSpec::Type::kSine:
      return sim::Sine{m.amplitude_deg * kRadPerDeg, m.period_s, m.phase_deg * kRadPerDeg, 0.0};
    case MotionSpec::Type::kRamp: return sim::ConstantRate{0.0, m.rate_deg_s * kRadPerDeg};
    case MotionSpec::Type::kSteps: break;
    case MotionSpec::Type::kRecorded: break;  // not a stage motion (prepare_recorded_variant)
  }
  return sim::Hold{0.0};
}

sim::StageTrajectory tracking_trajectory(const Scenario& s) {
  if (s.motion.type == MotionSpec::Type::kSteps) {
    std::vector<std::pair<double, double>> steps;
    for (const auto& [t, angle_deg] : s.motion.steps) steps.emplace_back(s.rest_s + t, angle_deg * kRadPerDeg);
    return sim::StageTrajectory::steps(steps, 0.0);
  }
  if (s.motion.moving_during_occlusion || s.experiment != Experiment::kTracking)
    return sim::StageTrajectory::after_rest(s.rest_s, platter_motion(s.motion));
  // Rest, the motion while the bias is accumulated, then the stage holds where the motion left it.
  const sim::AxisMotion m = platter_motion(s.motion);
  const double T = s.occlusion.accumulate_s;
  double end_angle = 0.0;
  if (const auto* sine = std::get_if<sim::Sine>(&m))
    end_angle = sine->offset_rad + sine->amplitude_rad * std::sin(2.0 * kPi * T / sine->period_s + sine->phase_rad);
  else if (const auto* ramp = std::get_if<sim::ConstantRate>(&m))
    end_angle = ramp->start_rad + ramp->rate_rad_s * T;
  std::vector<sim::Segment> segs;
  if (s.rest_s > 0) segs.push_back(sim::Segment::hold(s.rest_s));
  if (T > 0) segs.push_back(sim::Segment{T, {m, sim::Hold{}, sim::Hold{}}});
  segs.push_back(sim::Segment::hold(sim::kForever, end_angle));
  return sim::StageTrajectory(std::move(segs));
}


// Readings are stamped at the end of their averaging interval: those in (a, b].
std::pair<std::size_t, std::size_t> stamp_range(const std::vector<ImuSample>& imu, TimeNs a, TimeNs b) {
  const auto lo = std::upper_bound(imu.begin(), imu.end(), a, [](TimeNs t, const ImuSample& s) { return t < s.t_ns; });
  const auto hi = std::upper_bound(imu.begin(), imu.end(), b, [](TimeNs t, const ImuSample& s) { return t < s.t_ns; });
  return {static_cast<std::size_t>(lo - imu.begin()), static_cast<std::size_t>(hi - imu.begin())};
}


// A model built for recorded motion (models/handheld.xml): its marker is a mocap body.
bool marker_is_mocap(const sim::Model& model) {
  if (!model) return false;
  const int b = mj_name2id(model.get(), mjOBJ_BODY, sim::TestbedNames::marker_body);
  return b >= 0 && model->body_mocapid[b] >= 0;
}

// The calibration session's sensors: no scheduled occlusion, no drop-outs.
sensors::SensorSuiteParams calibration_sensor_params(const Scenario& s) { return {s.imu1, s.imu2, ots_params(s.ots)}; }

// The OTS sensor model's settings and the IMUs' truth at their readings: what every variant
// derives from its tracking truth.
void prepare_sensors(const Scenario& s, VariantSetup& setup) {
  sensors::OtsParams ots = ots_params(s.ots);
  if (s.experiment == Experiment::kTracking) {
    if (s.occlusion.schedule_window) ots.occlusion.windows.push_back({s.occlusion_start_s(), s.occlusion_end_s()});
    for (const auto& [a, b] : s.occlusion.extra_windows_s) ots.occlusion.windows.push_back({a, b});
    ots.occlusion.dropout.frame_probability = s.occlusion.dropout_probability;
  }
  setup.tracking_sensors = {s.imu1, s.imu2, ots};
  setup.tracking_inputs = sensors::sensor_inputs(setup.tracking, setup.tracking_sensors);
  setup.calibration_sensors = calibration_sensor_params(s);
  const TruthSample& first = setup.tracking.samples.front();
  setup.ots_cov_theta_O =
      sensors::predicted_covariance(ots, setup.tracking.rig, first.q_OM, first.p_OM_O).theta_O;
}

// motion.type recorded: the hand-held rig (models/handheld.xml) along the scenario's fitted
// recording (sim/recorded_truth.hpp), the truth step dividing both IMU periods; no calibration
// sequence (the scenario loader asks for calibration.source: truth).
VariantSetup prepare_recorded_variant(const Scenario& s, const VariantSetup* previous) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!s.motion.recorded) throw std::invalid_argument("prepare_variant: the recorded motion of '" + s.label + "' was not loaded");
  VariantSetup setup;
  const std::string path = sim::default_handheld_model_path();
  sim::World world = previous && marker_is_mocap(previous->model) ? sim::World(previous->model, path)
                                                                   : sim::World::load(path);
  setup.model = world.shared_model();
  sim::Testbed testbed(world);
  sim::RecordedTruthOptions o;
  o.duration_ns = s_to_ns(s.duration_s());
  o.dt_ns = sim::recorded_truth_step_ns({s_to_ns(1.0 / s.imu1.rate_hz), s_to_ns(1.0 / s.imu2.rate_hz)});
  o.origin_ns = s.motion.recorded_origin_ns;
  if (s.motion.frame == MotionSpec::Frame::kPlacement)
    o.ots = sim::look_at(s.ots.placement.position_m, s.ots.placement.look_at_m);
  for (const auto& [t, p] : s.hand.path) o.hand.push_back({s_to_ns(t), p});
  o.line_of_sight = s.occlusion.line_of_sight;
  o.line_of_sight_period_ns = std::max<TimeNs>(1, 5'000'000 / o.dt_ns) * o.dt_ns;  // ~5 ms, as the stage's
  setup.tracking = sim::record_recorded_truth(testbed, *s.motion.recorded, o);
  // The scene as the clips read it (the OTS pose, the hand).
  setup.tracking_options.duration_ns = o.duration_ns;
  setup.tracking_options.warmup_ns = 0;
  setup.tracking_options.ots = o.ots ? *o.ots : testbed.model_ots_pose();
  setup.tracking_options.hand = o.hand;
  setup.tracking_options.line_of_sight = o.line_of_sight;
  setup.tracking_start_ns = s_to_ns(s.rest_s);
  setup.occlusion_start_ns = s_to_ns(s.occlusion_start_s());
  setup.occlusion_end_ns = s_to_ns(s.occlusion_end_s());
  prepare_sensors(s, setup);
  setup.physics_s = seconds_since(t0);
  return setup;
}

}  // namespace

sensors::OtsParams ots_params(const OtsSpec& spec) {
  sensors::OtsParams p;
  p.rate_hz = spec.rate_hz;
  p.mode = spec.model == OtsSpec::Model::kFiducial ? sensors::OtsNoiseMode::fiducial : sensors::OtsNoiseMode::pose;
  if (spec.fle_lateral_mm >= 0) p.fle_lateral_sigma_m = spec.fle_lateral_mm * 1e-3;
  if (spec.fle_axial_mm >= 0) p.fle_axial_sigma_m = spec.fle_axial_mm * 1e-3;
  p.pose_orientation_sigma_deg = spec.orientation_noise_deg;
  p.pose_position_sigma_mm = spec.position_noise_mm;
  p.latency_s = spec.latency_ms * 1e-3;
  p.arrival_jitter_s = spec.jitter_ms * 1e-3;
  p.motion_noise_per_rad_s = spec.motion_noise_per_deg_s * kDegPerRad;  // growth per deg/s -> per rad/s
  p.outlier_probability = spec.outlier_probability;
  p.three_sphere_probability = spec.three_sphere_probability;
  p.correlated_sigma_rad = spec.correlated_noise_deg * kRadPerDeg;
  p.correlated_tau_s = spec.correlated_noise_tau_s;
  p.occlusion.volume.enabled = spec.enforce_volume;
  return p;
}

const TruthSample& truth_on_grid(const TruthTrajectory& truth, TimeNs t_ns) {
  const auto k = static_cast<std::size_t>(std::clamp<TimeNs>(t_ns / truth.dt_ns, 0,
                                                             static_cast<TimeNs>(truth.samples.size()) - 1));
  return truth.samples[k];
}

VariantSetup prepare_variant(const Scenario& s, const VariantSetup* previous, const PrepareOptions& options) {
  VariantSetup setup;
  // A failure frees setup.tracking's samples (or never makes them): a reader following them
  // stops first.
  const TruthProgress::AbandonOnUnwind abandon_on_failure(options.truth_progress);
  if (s.motion.type == MotionSpec::Type::kRecorded) {
    if (options.truth_progress) throw std::invalid_argument("prepare_variant: truth_progress is not for a recorded motion");
    return prepare_recorded_variant(s, previous);
  }
  const auto t0 = std::chrono::steady_clock::now();
  // The model is compiled once per run of the harness, then shared (fresh data per variant).
  sim::World world = previous && previous->model && !marker_is_mocap(previous->model)
                         ? sim::World(previous->model, sim::default_testbed_model_path())
                         : sim::World::load(sim::default_testbed_model_path());
  setup.model = world.shared_model();
  sim::Testbed testbed(world);

  const bool need_calibration = options.with_calibration && (s.experiment == Experiment::kCalibration ||
                                                            s.calibration.source == CalibrationSpec::Source::kEstimated);
  std::string key, readings_key;
  if (need_calibration) {
    Json k = Json::object();
    k["calibration"] = s.effective.at("calibration");
    k["ots"] = s.effective.at("ots");
    key = json_compact(k);
    // The session's readings also depend on the IMUs and the seed (the run index is the cache's).
    k["imu"] = s.effective.at("imu");
    k["seed"] = s.seed;
    readings_key = json_compact(k);
  }
  const bool reuse_calibration = need_calibration && previous && previous->calibration && previous->calibration_key == key;
  const bool reuse_readings = reuse_calibration && previous->calibration_readings &&
                              previous->calibration_readings_key == readings_key;
  setup.calibration_sensors = calibration_sensor_params(s);

  // The calibration sequence's static poses (and the asked run's readings of them): no state in
  // common with the tracking truth, so with a second thread they are simulated beside it.
  struct CalibrationPart {
    std::shared_ptr<const StaticTruth> truth;
    std::optional<CalibrationReadings> readings;
  };
  std::future<CalibrationPart> calibration_part;
  if (reuse_calibration) {
    setup.calibration = previous->calibration;
    setup.calibration_sequence = previous->calibration_sequence;
  } else if (need_calibration) {
    sim::CalibrationSequenceOptions co;
    co.pose_count = s.calibration.poses;
    co.settle_s = s.calibration.settle_s;
    co.record_s = s.calibration.record_s;
    setup.calibration_sequence = sim::CalibrationSequence(co);
    const OtsPlacement& place = s.ots.calibration_placement ? *s.ots.calibration_placement : s.ots.placement;
    const sim::OtsPose nominal = sim::look_at(place.position_m, place.look_at_m);
    sim::StaticPoseOptions oc;
    oc.ots = nominal;
    oc.ots_changes = setup.calibration_sequence.ots_schedule(nominal, place.look_at_m);
    oc.line_of_sight = true;  // poses facing away must not give OTS frames
    // Copies of what it reads: the main thread goes on writing `setup`.
    auto simulate_calibration = [sequence = setup.calibration_sequence, sensors = setup.calibration_sensors,
                                 oc = std::move(oc), seed = s.seed,
                                 run = reuse_readings ? std::nullopt : options.calibration_run](sim::Testbed& bed) {
      CalibrationPart part;
      part.truth = std::make_shared<const StaticTruth>(sim::record_static_poses(bed, sequence, oc));
      if (run) part.readings = read_calibration_session(*part.truth, sequence, sensors, seed, *run);
      return part;
    };
    if (options.threads >= 2) {
      calibration_part = std::async(std::launch::async, [model = setup.model, simulate_calibration] {
        sim::World own(model, sim::default_testbed_model_path());
        sim::Testbed bed(own);
        return simulate_calibration(bed);
      });
    } else {  // on this thread, after the tracking truth
      calibration_part = std::async(std::launch::deferred, [&testbed, simulate_calibration] { return simulate_calibration(testbed); });
    }
  }

  const sim::OtsPose track_pose = sim::look_at(s.ots.placement.position_m, s.ots.placement.look_at_m);
  sim::TruthRecordOptions opt;
  opt.duration_ns = s_to_ns(s.duration_s());
  opt.warmup_ns = s_to_ns(s.settle_s);
  opt.ots = track_pose;
  opt.line_of_sight = s.occlusion.line_of_sight;
  // Exposures fall on multiples of the OTS period; a 5 ms grid keeps the hand's edge within 5 ms.
  opt.line_of_sight_period_ns = 5'000'000;
  for (const auto& [t, p] : s.hand.path) opt.hand.push_back({s_to_ns(t), p});
  opt.progress = options.truth_progress;
  setup.tracking = sim::record_truth(testbed, tracking_trajectory(s), opt);
  opt.progress = nullptr;
  setup.tracking_options = opt;
  setup.tracking_start_ns = s_to_ns(s.rest_s);
  setup.occlusion_start_ns = s_to_ns(s.occlusion_start_s());
  setup.occlusion_end_ns = s_to_ns(s.occlusion_end_s());

  prepare_sensors(s, setup);

  std::optional<CalibrationReadings> readings;
  if (calibration_part.valid()) {
    CalibrationPart part = calibration_part.get();
    setup.calibration = std::move(part.truth);
    readings = std::move(part.readings);
  }
  if (need_calibration) {
    setup.calibration_key = key;
    setup.calibration_readings = reuse_readings ? previous->calibration_readings : std::make_shared<CalibrationReadingsCache>();
    setup.calibration_readings_key = readings_key;
    if (readings) {
      const std::uint64_t run = *options.calibration_run;
      setup.calibration_readings->get(run, [&] { return std::move(*readings); });
    }
  }
  setup.physics_s = seconds_since(t0);
  return setup;
}

double bias_drift_density(double random_walk, const sensors::TriadErrors& triad) {
  double gm2 = 0.0;
  for (int i = 0; i < 3; ++i)
    gm2 = std::max(gm2, 2.0 * std::pow(triad.bias_instability_sigma[i], 2) / triad.bias_instability_tau_s[i]);
  return std::sqrt(random_walk * random_walk + gm2);
}

FilterConfig derive_filter_config(const Scenario& s, const FilterSpec& spec, const VariantSetup& setup) {
  FilterConfig c;
  const sensors::ImuParams& imu = s.imu2;
  c.noise.gyroscope_noise_density = imu.gyroscope_noise_density;
  c.noise.gyroscope_random_walk = bias_drift_density(imu.gyroscope_random_walk, imu.gyro);
  c.noise.accelerometer_noise_density = std::max(s.imu1.accelerometer_noise_density, imu.accelerometer_noise_density);
  c.noise.accelerometer_random_walk = std::max(s.imu1.accelerometer_random_walk, imu.accelerometer_random_walk);
  // The OTS's correlated error (ots.correlated_noise_deg) has no filter state: its variance is
  // added to the white noise's, as the filter sees it.
  const double corr = s.ots.correlated_noise_deg * kRadPerDeg;
  const Mat3 ots_cov = setup.ots_cov_theta_O + Mat3::Identity() * corr * corr;
  c.noise.ots_orientation_cov_rad2 = ots_cov;
  c.noise.ots_orientation_sigma_rad = std::sqrt(ots_cov.trace() / 3.0);
  c.noise.tuning = spec.tuning;
  c.initial_gyro_bias_sigma_rad_s = spec.initial_gyro_bias_sigma_deg_s * kRadPerDeg;
  c.eskf.gate_probability = spec.gate_probability;
  c.eskf.robust_probability = spec.robust_probability.value_or(0.0);
  c.eskf.adaptive_ots_noise = spec.adaptive_ots_noise;
  c.eskf.tilt.enabled = spec.tilt_correction;
  // Scale-factor states when the gyro has scale errors: a 1 % scale error turns the 10 deg sine's
  // 12.6 deg/s into 0.13 deg/s of apparent rate, which a bias-only filter learns as bias.
  const double scale_sigma = imu.gyro.scale_factor_sigma.maxCoeff() + imu.gyro.scale_factor.cwiseAbs().maxCoeff();
  c.eskf.estimate_gyro_scale = spec.estimate_gyro_scale.value_or(scale_sigma > 0);
  if (c.eskf.estimate_gyro_scale) c.eskf.initial_gyro_scale_sigma = std::max(scale_sigma, 1e-4);
  c.eskf.estimate_gyro_misalignment = spec.estimate_gyro_misalignment;
  c.eskf.initial_gyro_misalignment_sigma_rad = spec.initial_gyro_misalignment_sigma_deg * kRadPerDeg;
  if (c.eskf.estimate_gyro_misalignment && !c.eskf.estimate_gyro_scale) {  // they come together
    c.eskf.estimate_gyro_scale = true;
    c.eskf.initial_gyro_scale_sigma = std::max(scale_sigma, 1e-3);
  }
  // The re-propagation history must cover the OTS latency with room for jitter.
  const double latency_s = s.ots.latency_ms * 1e-3 + 4.0 * s.ots.jitter_ms * 1e-3;
  c.eskf.history_capacity = std::max(64, static_cast<int>(std::ceil(latency_s * 2.0 * imu.rate_hz)) + 16);
  return c;
}

CalibrationReadings read_calibration_session(const StaticTruth& truth, const sim::CalibrationSequence& sequence,
                                             const sensors::SensorSuiteParams& sensors, std::uint64_t seed,
                                             std::uint64_t run) {
  const sensors::SensorRun sr = sensors::simulate_sensors_session(truth, sensors, seed, run, "calibration");
  std::vector<ImuSample> imu1, imu2;
  for (const ImuSample& x : sr.stream.imu) (x.imu == ImuId::I1 ? imu1 : imu2).push_back(x);
  CalibrationReadings r;
  r.true_accel_bias_I1 = sr.imu1_turn_on.accel_bias;
  r.true_accel_bias_I2 = sr.imu2_turn_on.accel_bias;
  for (const sim::CalibrationPose& p : sequence.poses()) {
    const auto [b1, e1] = stamp_range(imu1, p.record_start_ns, p.record_end_ns);
    const auto [b2, e2] = stamp_range(imu2, p.record_start_ns, p.record_end_ns);
    if (e1 - b1 < 2 || e2 - b2 < 2) continue;
    CalibrationReadings::Pose m{Vec3::Zero(), Vec3::Zero(), std::nullopt};
    for (std::size_t i = b1; i < e1; ++i) m.a1 += imu1[i].accel_m_s2;
    for (std::size_t i = b2; i < e2; ++i) m.a2 += imu2[i].accel_m_s2;
    m.a1 /= static_cast<double>(e1 - b1);
    m.a2 /= static_cast<double>(e2 - b2);
    std::vector<Quat> qs;
    for (const OtsSample& o : sr.stream.ots)
      if (o.visible && o.t_ns >= p.record_start_ns && o.t_ns < p.record_end_ns) qs.push_back(o.q_OM);
    if (qs.size() >= 3) m.q_OM = calib::average_rotation(qs);
    r.poses.push_back(m);
  }
  return r;
}

std::shared_ptr<const CalibrationReadings> CalibrationReadingsCache::get(std::uint64_t run,
                                                                        const std::function<CalibrationReadings()>& make) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    const auto it = runs_.find(run);
    if (it != runs_.end()) return it->second;
  }
  // Made outside the lock (the costly part); two threads never ask for the same run at once,
  // and if they did the second result, equal to the first, would be dropped.
  auto made = std::make_shared<const CalibrationReadings>(make());
  const std::lock_guard<std::mutex> lock(mutex_);
  return runs_.emplace(run, std::move(made)).first->second;
}

CalibrationOutcome estimate_calibration(const Scenario& s, const VariantSetup& setup, std::uint64_t run) {
  CalibrationOutcome out;
  out.estimated = true;
  const auto make = [&] {
    return read_calibration_session(*setup.calibration, setup.calibration_sequence, setup.calibration_sensors, s.seed, run);
  };
  const std::shared_ptr<const CalibrationReadings> readings =
      setup.calibration_readings ? setup.calibration_readings->get(run, make)
                                 : std::make_shared<const CalibrationReadings>(make());
  const std::vector<CalibrationReadings::Pose>& poses = readings->poses;
  std::vector<Vec3> a1, a2;
  for (const CalibrationReadings::Pose& m : poses) {
    a1.push_back(m.a1);
    a2.push_back(m.a2);
  }

  // Eq. (1): the DC bias is the centre of the sphere of radius g0 through the pose means.
  calib::SphereFitOptions so;
  so.radius = kStandardGravity;
  out.sphere_I1 = calib::fit_sphere(a1, so);
  out.sphere_I2 = calib::fit_sphere(a2, so);
  std::function<Vec3(const Vec3&)> correct1 = [&](const Vec3& a) { return out.sphere_I1.correct(a); };
  std::function<Vec3(const Vec3&)> correct2 = [&](const Vec3& a) { return out.sphere_I2.correct(a); };
  Vec3 bias1 = out.sphere_I1.bias, bias2 = out.sphere_I2.bias;
  if (s.calibration.model == CalibrationSpec::AccelModel::kEllipsoid) {
    calib::EllipsoidFitOptions eo;
    eo.gravity = kStandardGravity;
    out.ellipsoid_I1 = calib::fit_ellipsoid(a1, eo);
    out.ellipsoid_I2 = calib::fit_ellipsoid(a2, eo);
    correct1 = [&](const Vec3& a) { return out.ellipsoid_I1->correct(a); };
    correct2 = [&](const Vec3& a) { return out.ellipsoid_I2->correct(a); };
    bias1 = out.ellipsoid_I1->bias;
    bias2 = out.ellipsoid_I2->bias;
  }

  // Eq. (2) on the poses in which the OTS saw the marker.
  std::vector<calib::AlignmentPose> ap;
  for (const CalibrationReadings::Pose& m : poses)
    if (m.q_OM) ap.push_back({correct1(m.a1), correct2(m.a2), *m.q_OM});
  out.poses_seen = static_cast<int>(ap.size());
  out.pose_means_I1 = a1;
  out.pose_means_I2 = a2;
  calib::AlignmentOptions ao;
  ao.gravity = kStandardGravity;
  out.alignment = calib::align_axes(ap, ao);

  const Vec3 true_b1 = readings->true_accel_bias_I1, true_b2 = readings->true_accel_bias_I2;
  out.accel_bias_error_I1 = bias1 - true_b1;
  out.accel_bias_error_I2 = bias2 - true_b2;
  const Quat true_q_OI1 = setup.tracking.samples.front().q_OI1;
  out.q_MI2_error_deg = so3::angle_between(out.alignment->q_MI2, setup.tracking.rig.q_MI2) * kDegPerRad;
  out.q_OI1_error_deg = so3::angle_between(out.alignment->q_OI1, true_q_OI1) * kDegPerRad;

  out.fusion.q_MI2 = out.alignment->q_MI2;
  out.fusion.q_OI1 = out.alignment->q_OI1;
  out.fusion.q_OI1_known = out.alignment->q_OI1_fully_observable();
  out.fusion.accel_bias_I1 = bias1;
  out.fusion.accel_bias_I2 = bias2;
  if (out.ellipsoid_I1) {  // extended Eq. (1): a = T K (s - b), as the alignment above used
    out.fusion.accel_correction_I1 = out.ellipsoid_I1->transform;
    out.fusion.accel_correction_I2 = out.ellipsoid_I2->transform;
  }
  // The tilt update's systematic floor, per axis across gravity [rad ~ g0]:
  //   sigma_sys^2 = s_res^2 + (tr C_MI2 + tr C_OI1) / 3 + sum_k (tr C_bk / 3 + v_k) / g0^2,
  // s_res = what Eq. (2) leaves after the fit (residual_sigma_across_g0), C_* the alignment's and
  // Eq. (1)'s covariances, and v_k the accelerometer bias drift between the calibration (its
  // session's own bias process, averaged over its T_cal: a third of the drift) and the occlusion
  // start t_occ of the tracking session: v_k = q_k (T_cal / 3 + t_occ), with the drift rate
  // q_k = rw_k^2 + 2 sigma_bi,k^2 / tau_k (random walk plus Gauss-Markov on horizons << tau).
  const auto drift_rate = [](const sensors::ImuParams& p) {
    return std::pow(bias_drift_density(p.accelerometer_random_walk, p.accel), 2);
  };
  const double T_cal = ns_to_s(setup.calibration->duration_ns);
  const double horizon_s = T_cal / 3.0 + ns_to_s(setup.occlusion_start_ns);
  const Mat3 cb1 = out.ellipsoid_I1 ? out.ellipsoid_I1->cov_bias : out.sphere_I1.cov_bias;
  const Mat3 cb2 = out.ellipsoid_I2 ? out.ellipsoid_I2->cov_bias : out.sphere_I2.cov_bias;
  const double g2 = kStandardGravity * kStandardGravity;
  const double bias_var = (cb1.trace() / 3.0 + drift_rate(s.imu1) * horizon_s) / g2 +
                          (cb2.trace() / 3.0 + drift_rate(s.imu2) * horizon_s) / g2;
  const double res = out.alignment->residual_sigma_across_g0;
  out.fusion.tilt_sigma_rad =
      std::sqrt(res * res + (out.alignment->cov_MI2.trace() + out.alignment->cov_OI1.trace()) / 3.0 + bias_var);
  out.fusion.p_MT_M = setup.tracking.rig.p_MT_M;
  return out;
}

double bias_floor_deg_s(const Scenario& s, const VariantSetup& setup, double visible_s) {
  if (visible_s <= 0) return std::numeric_limits<double>::infinity();
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(setup.ots_cov_theta_O);
  double sum = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double sigma = std::sqrt(std::max(eig.eigenvalues()[i], 1e-18));
    const double f = metrics::bias_estimation_floor(sigma, 1.0 / s.ots.rate_hz, s.imu2.gyroscope_noise_density,
                                                    visible_s, s.imu2.gyroscope_random_walk);
    sum += f * f;
  }
  return std::sqrt(sum) * kDegPerRad;
}

void RunTraces::add(FilterTrace&& ft) {
  if (error_deg.empty()) t_s = std::move(ft.t_s);
  error_deg.push_back(std::move(ft.error_deg));
  sigma_deg.push_back(std::move(ft.sigma_deg));
  nees_theta.push_back(std::move(ft.nees_theta));
  nis.push_back(std::move(ft.nis));
  nis_count.push_back(std::move(ft.nis_count));
  nis_dof.push_back(ft.nis_dof);
}

PreparedRun prepare_run(const Scenario& s, const VariantSetup& setup, std::uint64_t run) {
  PreparedRun pr;
  pr.run = run;
  const TruthTrajectory& truth = setup.tracking;
  pr.sensors = sensors::simulate_sensors(truth, setup.tracking_sensors, s.seed, run, &setup.tracking_inputs);
  const sensors::SensorRun& sr = pr.sensors;

  // Calibration: estimated from the simulated static poses (the default), or the truth.
  if (s.calibration.source == CalibrationSpec::Source::kEstimated) {
    pr.calibration = estimate_calibration(s, setup, run);
  } else {
    pr.calibration.fusion.q_MI2 = truth.rig.q_MI2;
    pr.calibration.fusion.q_OI1 = truth.samples.front().q_OI1;
    pr.calibration.fusion.accel_bias_I1 = sr.imu1_turn_on.accel_bias;
    pr.calibration.fusion.accel_bias_I2 = sr.imu2_turn_on.accel_bias;
    pr.calibration.fusion.p_MT_M = truth.rig.p_MT_M;
  }
  FusionCalibration& cal = pr.filter_calibration;
  cal = pr.calibration.fusion;
  // A mounting error the calibration left (CalibrationSpec::mounting_error_deg): the filters'
  // R_MI2 is off by it.
  if (s.calibration.mounting_error_deg.squaredNorm() > 0)
    cal.q_MI2 = (so3::exp_quat(-s.calibration.mounting_error_deg * kRadPerDeg) * cal.q_MI2).normalized();

  // Gyro bias at the start-up rest: the mean IMU2 rate over the rest (section 2.2.2's starting
  // point and the `gyro` baseline's only bias).
  std::vector<Vec3> rest_rates;
  for (const ImuSample& x : sr.stream.imu)
    if (x.imu == ImuId::I2 && x.t_ns <= setup.tracking_start_ns) rest_rates.push_back(x.gyro_rad_s);
  if (rest_rates.size() >= 2) cal.gyro_bias_I2 = calib::gyro_bias_at_rest(rest_rates).bias;

  // True bias of IMU2 at the occlusion start, for the bias NEES.
  for (const sensors::ImuBiasSample& b : sr.imu2_bias)
    if (b.t_ns <= setup.occlusion_start_ns) pr.true_gyro_bias_at_occlusion = b.gyro_rad_s;
  pr.gyro_bias_truth_change_deg_s = (pr.true_gyro_bias_at_occlusion - cal.gyro_bias_I2).norm() * kDegPerRad;

  // Raw OTS error while visible (before the window), and its component about the stage axis.
  double sq = 0, ax_sum = 0, ax_sq = 0;
  int n = 0;
  for (const OtsSample& o : sr.stream.ots) {
    if (!o.visible || o.t_ns < setup.tracking_start_ns || o.t_ns >= setup.occlusion_start_ns) continue;
    const TruthSample ts = sensors::truth_at(truth, o.t_ns);
    const Vec3 d = so3::log(o.q_OM * ts.q_OM.conjugate());
    sq += d.squaredNorm();
    const double a = d.dot(truth.rig.stage_axis_O);
    ax_sum += a;
    ax_sq += a * a;
    ++n;
  }
  if (n > 0) {
    pr.rms_visible_raw_deg = std::sqrt(sq / n) * kDegPerRad;
    const double mean = ax_sum / n;
    pr.ots_noise_about_stage_axis_deg = std::sqrt(std::max(0.0, ax_sq / n - mean * mean)) * kDegPerRad;
  }
  pr.events = sensors::arrival_order(sr.stream);
  return pr;
}

FilterRunMetrics run_filter(const Scenario& s, const VariantSetup& setup, const PreparedRun& pr,
                            const FilterSpec& spec, FilterTrace* trace, const EstimateObserver& observer) {
  const TruthTrajectory& truth = setup.tracking;
  EvaluationInputs in;
  in.stream = &pr.sensors.stream;
  in.events = &pr.events;
  in.window = {setup.tracking_start_ns, setup.occlusion_start_ns, setup.occlusion_end_ns};
  in.reference = [&truth](TimeNs t_ns, Quat& q) {
    q = truth_on_grid(truth, t_ns).q_OM;
    return true;
  };
  in.tip_dir_M = truth.rig.p_MT_M;
  in.instrument_length_m = s.instrument_length_mm * 1e-3;
  in.q_MI2 = pr.filter_calibration.q_MI2;
  in.true_gyro_bias_at_occlusion = pr.true_gyro_bias_at_occlusion;
  std::unique_ptr<Filter> filter = make_filter(spec.name, derive_filter_config(s, spec, setup), pr.filter_calibration);
  return evaluate_filter(*filter, in, trace, observer);
}

RunMetrics run_once(const Scenario& s, const VariantSetup& setup, std::uint64_t run, RunTraces* traces,
                    const RunObserver* observer) {
  const PreparedRun pr = prepare_run(s, setup, run);
  if (observer && observer->on_streams) observer->on_streams(pr.sensors);
  RunMetrics rm;
  rm.run = run;
  rm.calibration = pr.calibration;
  rm.rms_visible_raw_deg = pr.rms_visible_raw_deg;
  rm.ots_noise_about_stage_axis_deg = pr.ots_noise_about_stage_axis_deg;
  rm.gyro_bias_truth_change_deg_s = pr.gyro_bias_truth_change_deg_s;
  if (traces) *traces = RunTraces{};
  FilterTrace ft;
  for (std::size_t fi = 0; fi < s.filters.size(); ++fi) {
    const bool watched = observer && observer->on_estimate && observer->filter_index == fi;
    rm.filters.push_back(run_filter(s, setup, pr, s.filters[fi], traces ? &ft : nullptr,
                                    watched ? observer->on_estimate : EstimateObserver{}));
    if (traces) traces->add(std::move(ft));
  }
  return rm;
}

bool parallel_runs(int runs, int threads, const std::function<void(int)>& body,
                   const std::function<void(int, int)>& progress, const std::function<bool()>& stop) {
  std::atomic<int> next{0};
  std::atomic<int> done{0};
  std::atomic<bool> stopped{false};
  std::mutex mu;
  std::exception_ptr error;
  auto worker = [&] {
    for (;;) {
      if (stop && stop()) {
        stopped = true;
        return;
      }
      const int i = next.fetch_add(1);
      if (i >= runs) return;
      {
        std::lock_guard<std::mutex> lock(mu);
        if (error) return;
      }
      try {
        body(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!error) error = std::current_exception();
        return;
      }
      const int d = done.fetch_add(1) + 1;
      if (progress) {
        std::lock_guard<std::mutex> lock(mu);
        progress(d, runs);
      }
    }
  };
  const int n = std::max(1, std::min(threads, runs));
  std::vector<std::thread> pool;
  for (int t = 1; t < n; ++t) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
  return !stopped;
}

MonteCarloResult run_monte_carlo(const Scenario& s, const VariantSetup& setup, const MonteCarloOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const int runs = o.runs > 0 ? o.runs : s.runs;
  MonteCarloResult out;
  out.runs.resize(static_cast<std::size_t>(runs));
  out.traces.resize(static_cast<std::size_t>(runs));
  const bool complete = parallel_runs(
      runs, o.threads,
      [&](int i) {
        const auto k = static_cast<std::size_t>(i);
        out.runs[k] = run_once(s, setup, o.first_run + static_cast<std::uint64_t>(i), &out.traces[k]);
      },
      o.progress, o.stop);
  out.interrupted = !complete;
  out.wall_s = seconds_since(t0);
  return out;
}

}  // namespace otsimu::bench
