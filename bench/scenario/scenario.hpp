#pragma once
// A scenario: one YAML file (schema in scenarios/README.md), loaded strictly and immutable after
// loading. A file with `variants:` becomes one Scenario per variant, in file order; each carries
// its label, the values it sweeps and the effective settings (defaults filled in) for the report.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "bench/io/json.hpp"
#include "fusion/filters/noise.hpp"
#include "fusion/name_value.hpp"
#include "fusion/types.hpp"
#include "sim/recorded_motion.hpp"
#include "sim/sensors/imu_model.hpp"

namespace otsimu::bench {

// Each struct lists its YAML keys once, in a Serialize (fusion/name_value.hpp): the strict loader,
// the effective-scenario echo of summary.json and the writers walk it (bench/scenario/archive.hpp).
// Defaults are the member initialisers.

// What a run can do (README, "Limits and guarantees"): every time of the timeline within
// kMaxRunS, at most kMaxImuSamples per IMU over the whole run, an IMU rate the simulator can
// sample (ImuParams::Serialize's range). A scenario beyond them is refused at load, before any
// physics runs.
inline constexpr double kMaxRunS = 1000.0;
inline constexpr double kMaxImuSamples = 2e6;
inline constexpr double kMaxImuRateHz = 10000.0;  // = the range of ImuParams::rate_hz
// A time of the timeline: in [lo, kMaxRunS], or (lo, kMaxRunS].
inline Range run_time(double lo = 0.0, bool lo_exclusive = false) {
  return {lo, kMaxRunS, lo_exclusive, false};
}

enum class Experiment { kTracking, kCalibration };
inline constexpr std::pair<std::string_view, Experiment> kExperimentNames[] = {
    {"tracking", Experiment::kTracking}, {"calibration", Experiment::kCalibration}};

// The stage's motion after the start-up rest (platter angle about the vertical), or a recorded
// hand-held motion replayed in models/handheld.xml (type recorded; sim/recorded_truth.hpp).
struct MotionSpec {
  enum class Type { kStatic, kSine, kRamp, kSteps, kRecorded };
  Type type = Type::kSine;
  double amplitude_deg = 10.0;  // sine
  double period_s = 5.0;        // sine
  double phase_deg = 0.0;       // sine
  double rate_deg_s = 0.0;      // ramp
  std::vector<std::pair<double, double>> steps;  // steps: (time after rest [s], angle [deg])
  // false: the stage stops where it is when the occlusion window starts (the paper's Table 4:
  // the bias is accumulated while moving, then the marker is lost at rest); true: it keeps
  // moving (Table 5).
  bool moving_during_occlusion = true;

  // recorded: the pose series of one file (paths relative to the scenario file that names them),
  // either an HDF5 recording (bench/io/hdf5_recording.hpp, `hdf5_layout` its layout spec) or
  // otsimu's own truth.csv / ots.csv (`format: otsimu`; which one from the header).
  enum class Format { kOtsimu };
  // The frame of the recorded poses: world (the OTS stands at W's origin, O = W, gravity along
  // -z_O: BROAD's ENU frame) or placement (the OTS at ots.placement, as in the testbed whose
  // truth.csv is replayed).
  enum class Frame { kWorld, kPlacement };
  std::string hdf5;
  std::string hdf5_layout = "broad";
  std::string file;
  Format format = Format::kOtsimu;
  Frame frame = Frame::kWorld;
  double knot_s = 0.025;         // spline knot spacing [s] (sim/recorded_motion.hpp)
  std::optional<double> from_s;  // replayed part [from_s, to_s] of the recording, seconds from
  std::optional<double> to_s;    // its first sample; t = 0 of the run is from_s
  // Filled when the scenario is loaded (not keys): the fitted motion, the recording's clock
  // reading at t = 0 of the run, the replayed span and the file read.
  std::shared_ptr<const sim::RecordedMotion> recorded;
  TimeNs recorded_origin_ns = 0;
  double recorded_span_s = 0.0;
  std::filesystem::path recorded_path;

  static constexpr std::pair<std::string_view, Type> kTypeNames[] = {{"static", Type::kStatic},
                                                                     {"sine", Type::kSine},
                                                                     {"ramp", Type::kRamp},
                                                                     {"steps", Type::kSteps},
                                                                     {"recorded", Type::kRecorded}};
  static constexpr std::pair<std::string_view, Format> kFormatNames[] = {{"otsimu", Format::kOtsimu}};
  static constexpr std::pair<std::string_view, Frame> kFrameNames[] = {{"world", Frame::kWorld},
                                                                       {"placement", Frame::kPlacement}};
  // The keys of the type's motion only; the others are unknown keys.
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit(OTSIMU_NVP(type).names(kTypeNames));
    if (type != Type::kRecorded) a->Visit(OTSIMU_NVP(moving_during_occlusion));
    if (type == Type::kSine) {
      a->Visit(OTSIMU_NVP(amplitude_deg).in(Range::between(0, 90)));
      a->Visit(OTSIMU_NVP(period_s).in(Range::between(0.2, 1e4)));
      a->Visit(OTSIMU_NVP(phase_deg));
    } else if (type == Type::kRamp) {
      a->Visit(OTSIMU_NVP(rate_deg_s).in(Range::between(-90, 90)).required());
    } else if (type == Type::kSteps) {
      a->VisitMaps("steps", &steps, true, [&](auto* st, std::pair<double, double>& step, std::size_t k) {
        st->Visit(MakeNameValue("t_s", &step.first).in(Range::at_least(0)).required());
        st->Visit(MakeNameValue("angle_deg", &step.second).in(Range::between(-180, 180)).required());
        if (k > 0 && step.first <= steps[k - 1].first) st->Fail("t_s", "step times must increase");
      });
    } else if (type == Type::kRecorded) {
      serialize_recorded(a);
    }
  }

 private:
  template <typename Archive>
  void serialize_recorded(Archive* a) {
    a->Visit(OTSIMU_NVP(hdf5));
    if (!hdf5.empty()) a->Visit(OTSIMU_NVP(hdf5_layout));
    a->Visit(OTSIMU_NVP(file));
    if (!file.empty()) a->Visit(OTSIMU_NVP(format).names(kFormatNames));
    if (hdf5.empty() == file.empty())
      a->Fail(hdf5.empty() ? "type" : "file", "a recorded motion needs exactly one of `hdf5: PATH` and `file: PATH`");
    a->Visit(OTSIMU_NVP(frame).names(kFrameNames));
    a->Visit(OTSIMU_NVP(knot_s).in(Range::between(0.005, 2.0)));
    a->Visit(OTSIMU_NVP(from_s).in(Range::at_least(0)));
    a->Visit(OTSIMU_NVP(to_s).in(Range::positive()));
    if (from_s && to_s && *to_s <= *from_s) a->Fail("to_s", "must be greater than from_s = " + std::to_string(*from_s));
  }
};

// Where the OTS camera stands: its position and the point its viewing axis (+z of O) aims at,
// both in the world [m].
struct OtsPlacement {
  Vec3 position_m = Vec3(-0.965926, 0.0, 1.373819);  // models/testbed.xml default: 1 m, 15 deg up
  Vec3 look_at_m = Vec3(0.0, 0.0, 1.115);             // the gimbal centre (marker centroid)

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit(OTSIMU_NVP(position_m));
    a->Visit(OTSIMU_NVP(look_at_m));
    if ((look_at_m - position_m).norm() < 0.05) a->Fail("look_at_m", "must be at least 5 cm from position_m");
  }
};

struct OtsSpec {
  enum class Model { kFiducial, kPose };
  Model model = Model::kFiducial;
  double rate_hz = 20.0;
  double fle_lateral_mm = -1.0;  // < 0: the sensor model's default
  double fle_axial_mm = -1.0;
  double orientation_noise_deg = 0.12;  // pose model, per axis
  double position_noise_mm = 0.25;      // pose model, per axis
  double latency_ms = 0.0;
  double jitter_ms = 0.0;
  double motion_noise_per_deg_s = 0.0;   // FLE growth with the marker's angular speed (motion blur)
  double outlier_probability = 0.0;      // per frame: a wrong sphere correspondence
  double three_sphere_probability = 0.0;  // per frame: the pose from three spheres
  double correlated_noise_deg = 0.0;      // a Gauss-Markov orientation error, per axis (a real rig in motion)
  double correlated_noise_tau_s = 1.0;    // its correlation time
  bool enforce_volume = true;
  OtsPlacement placement;                  // while tracking
  std::optional<OtsPlacement> calibration_placement;  // while calibrating (default: the same)

  static constexpr std::pair<std::string_view, Model> kModelNames[] = {{"fiducial", Model::kFiducial},
                                                                       {"pose", Model::kPose}};
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit(OTSIMU_NVP(model).names(kModelNames));
    a->Visit(OTSIMU_NVP(rate_hz).in(Range::between(1, 1000)));
    if (model == Model::kFiducial) {
      a->Visit(OTSIMU_NVP(fle_lateral_mm).in(Range::at_least(-1)));
      a->Visit(OTSIMU_NVP(fle_axial_mm).in(Range::at_least(-1)));
    } else {
      a->Visit(OTSIMU_NVP(orientation_noise_deg).in(Range::at_least(0)));
      a->Visit(OTSIMU_NVP(position_noise_mm).in(Range::at_least(0)));
    }
    a->Visit(OTSIMU_NVP(latency_ms).in(Range::between(0, 1000)));
    a->Visit(OTSIMU_NVP(jitter_ms).in(Range::between(0, 100)));
    a->Visit(OTSIMU_NVP(motion_noise_per_deg_s).in(Range::between(0, 10)));
    a->Visit(OTSIMU_NVP(outlier_probability).in(Range::between(0, 1)));
    a->Visit(OTSIMU_NVP(three_sphere_probability).in(Range::between(0, 1)));
    a->Visit(OTSIMU_NVP(correlated_noise_deg).in(Range::between(0, 10)));
    a->Visit(OTSIMU_NVP(correlated_noise_tau_s).in(Range::between(1e-3, 1e4)));
    a->Visit(OTSIMU_NVP(enforce_volume));
    a->Visit(OTSIMU_NVP(placement));
    a->Visit(OTSIMU_NVP(calibration_placement).seeded(&placement));  // given: starts from `placement`
  }
};

struct OcclusionSpec {
  double accumulate_s = 10.0;  // visible motion after the rest, before the measured window
  double window_s = 10.0;      // the measured occlusion window
  std::vector<std::pair<double, double>> extra_windows_s;  // further scheduled [start, end)
  double dropout_probability = 0.0;  // per OTS frame
  bool line_of_sight = false;        // ray casts to each sphere (needs the hand to matter)
  // true: the OTS is told to hide the marker over the measured window; false: only geometry
  // (line of sight, volume) or drop-outs hide it there (e.g. a hand scenario).
  bool schedule_window = true;

  // `rest_s`: the start-up rest before the timeline's visible motion (Scenario::rest_s); the run
  // ends at rest_s + accumulate_s + window_s, and so must every window. `recorded_span_s` > 0: the
  // run is a recorded motion of that span instead; the measured window must lie within it unless
  // it is not scheduled (schedule_window: false), and so must every window.
  template <typename Archive>
  void Serialize(Archive* a, double rest_s = 0.0, double recorded_span_s = 0.0) {
    // No visible motion before the window leaves the filters nothing to accumulate: NaN figures.
    a->Visit(OTSIMU_NVP(accumulate_s).in(run_time(0.0, true)));
    a->Visit(OTSIMU_NVP(window_s).in(run_time(0.1, true)));
    const double timeline_end_s = rest_s + accumulate_s + window_s;
    if (timeline_end_s > kMaxRunS)
      a->Fail("window_s", "the run (rest_s + accumulate_s + window_s = " + std::to_string(timeline_end_s) +
                              " s) is longer than the " + std::to_string(static_cast<int>(kMaxRunS)) + " s limit");
    const bool recorded = recorded_span_s > 0;
    const double run_end_s = recorded ? recorded_span_s : timeline_end_s;
    // Windows of [start_s, end_s] within the run: one past the end hides nothing the metrics see.
    a->VisitMaps("windows", &extra_windows_s, false, [&](auto* w, std::pair<double, double>& win, std::size_t) {
      w->Visit(MakeNameValue("start_s", &win.first).in(Range::at_least(0)).required());
      w->Visit(MakeNameValue("end_s", &win.second).in(Range::at_least(0)).required());
      if (win.second <= win.first) w->Fail("end_s", "must be greater than start_s = " + std::to_string(win.first));
      if (win.second > run_end_s)
        w->Fail("end_s", "is beyond the run's end at " + std::to_string(run_end_s) +
                             (recorded ? " s (the recorded motion's span)"
                                       : " s (motion.rest_s + occlusion.accumulate_s + occlusion.window_s)"));
    });
    a->Visit(OTSIMU_NVP(dropout_probability).in(Range::between(0, 1)));
    a->Visit(OTSIMU_NVP(line_of_sight));
    a->Visit(OTSIMU_NVP(schedule_window));
    if (recorded && schedule_window && timeline_end_s > recorded_span_s)
      a->Fail("window_s", "the measured window ends at rest_s + accumulate_s + window_s = " + std::to_string(timeline_end_s) +
                              " s, beyond the recorded motion's span of " + std::to_string(recorded_span_s) +
                              " s; shorten the timeline or set occlusion.schedule_window: false");
  }
};

// The occluder: piecewise-linear positions (t [s], x, y, z [m]) in the world.
struct HandSpec {
  std::vector<std::pair<double, Vec3>> path;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->VisitMaps("path", &path, true, [&](auto* p, std::pair<double, Vec3>& point, std::size_t k) {
      p->Visit(MakeNameValue("t_s", &point.first).in(Range::at_least(0)).required());
      p->Visit(MakeNameValue("position_m", &point.second).required());
      if (k > 0 && point.first <= path[k - 1].first) p->Fail("t_s", "times must increase along the path");
    });
  }
};

struct CalibrationSpec {
  enum class Source { kEstimated, kTruth };
  enum class AccelModel { kSphere, kEllipsoid };
  Source source = Source::kEstimated;
  AccelModel model = AccelModel::kSphere;
  int poses = 60;
  double settle_s = 1.0;
  double record_s = 2.0;
  // A marker-IMU mounting error the calibration left (a fixed rotation vector, marker frame): the
  // filters are given R_MI2 = Exp(-error) R_MI2_calibrated. Zero on the paper's rig.
  Vec3 mounting_error_deg = Vec3::Zero();

  static constexpr std::pair<std::string_view, Source> kSourceNames[] = {{"estimated", Source::kEstimated},
                                                                         {"truth", Source::kTruth}};
  static constexpr std::pair<std::string_view, AccelModel> kModelNames[] = {{"sphere", AccelModel::kSphere},
                                                                            {"ellipsoid", AccelModel::kEllipsoid}};
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit(OTSIMU_NVP(source).names(kSourceNames));
    a->Visit(OTSIMU_NVP(model).names(kModelNames));
    a->Visit(OTSIMU_NVP(poses).in(Range::between(1, 10000)));
    a->Visit(OTSIMU_NVP(settle_s).in(Range::between(0.1, 60)));
    a->Visit(OTSIMU_NVP(record_s).in(Range::between(0.1, 60)));
    a->Visit(OTSIMU_NVP(mounting_error_deg));
    if (!(mounting_error_deg.norm() <= 45.0)) a->Fail("mounting_error_deg", "must be a rotation of at most 45 deg");
  }
};

struct FilterSpec {
  std::string name;          // paper | eskf | gyro
  NoiseTuning tuning;        // multiplies the variances derived from the sensor parameters
  double gate_probability = 0.9999;  // eskf chi-square gate
  // eskf robust OTS updates beyond this chi2(3) point (0: off). Unset: off in the bench; replay's
  // motion calibration sets 0.99 (real trackers have outlier frames).
  std::optional<double> robust_probability;
  // eskf: the OTS noise adapted by covariance matching on the innovations (EskfOptions).
  bool adaptive_ots_noise = false;
  // eskf: the accelerometer tilt correction during occlusion (Eq. 2). Off by default: the
  // gravity residual after calibration (Table 3: ~0.01 g0, i.e. ~0.5 deg, and correlated across
  // updates) exceeds what the per-update noise floor of the correction assumes, and the
  // correction then pulls the estimate by about that angle (measured: eskf 3x above the floor
  // with it on, within 1.4x with it off).
  bool tilt_correction = false;
  // eskf: add gyro scale-factor states (their prior sigma is the IMU's scale_factor_sigma). The
  // default: on when the IMU model has scale errors, as a datasheet would say.
  std::optional<bool> estimate_gyro_scale;
  // eskf: add IMU2 mounting-error states (and the scale states with them), prior sigma in deg.
  bool estimate_gyro_misalignment = false;
  double initial_gyro_misalignment_sigma_deg = 0.5;
  // Prior sigma of the start-up-rest gyro bias per axis: how far the bias may have drifted since
  // (temperature, shock). Not a tuning knob for the truth: a statement about the hardware.
  double initial_gyro_bias_sigma_deg_s = 0.1;

  // A filter given as a mapping (`filters: [{name: eskf, ...}]`); a bare name is the defaults.
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit(OTSIMU_NVP(name).required());
    a->Visit(OTSIMU_NVP(gate_probability).in(Range::between(0.5, 1.0 - 1e-12)));
    a->Visit(OTSIMU_NVP(robust_probability).in(Range::between(0.0, 1.0 - 1e-12)));
    a->Visit(OTSIMU_NVP(adaptive_ots_noise));
    a->Visit(OTSIMU_NVP(tilt_correction));
    a->Visit(OTSIMU_NVP(estimate_gyro_scale));
    a->Visit(OTSIMU_NVP(estimate_gyro_misalignment));
    a->Visit(OTSIMU_NVP(initial_gyro_misalignment_sigma_deg).in(Range::between(1e-6, 10.0)));
    a->Visit(OTSIMU_NVP(initial_gyro_bias_sigma_deg_s).in(Range::positive()));
    a->Visit(OTSIMU_NVP(tuning));
  }
};

// The variance multipliers of NoiseTuning by their YAML names (`filters[i].tuning.<key>` and
// `tuning.<filter>.<key>`), in the order of NoiseTuning::Serialize (their one list); `otsimu
// tune` searches over these names.
struct NoiseTuningKey {
  std::string name;
  std::size_t index;  // in NoiseTuning::Serialize
  double& of(NoiseTuning& t) const;
  double of(const NoiseTuning& t) const;
};
std::span<const NoiseTuningKey> noise_tuning_keys();

struct PaperFigure {
  std::string table;           // e.g. "4"
  std::string what;            // e.g. "divergence rate [deg/s]"
  std::vector<double> values;  // one per variant, in the file's variant order

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit(OTSIMU_NVP(table).required());
    a->Visit(OTSIMU_NVP(what));
    a->Visit(OTSIMU_NVP(values).required());
  }
};

struct Scenario {
  std::filesystem::path file;
  std::string name;
  std::string description;
  Experiment experiment = Experiment::kTracking;
  std::uint64_t seed = 1;
  int runs = 100;
  double settle_s = 1.0;  // servo settling before t = 0 (not recorded)
  double rest_s = 5.0;    // start-up rest: the gyro bias is measured here
  MotionSpec motion;
  OtsSpec ots;
  sensors::ImuParams imu1;
  sensors::ImuParams imu2;
  OcclusionSpec occlusion;
  HandSpec hand;
  CalibrationSpec calibration;
  std::vector<FilterSpec> filters;
  double instrument_length_mm = 300.0;
  std::optional<PaperFigure> paper;

  // Variant bookkeeping.
  std::size_t variant_index = 0;
  std::size_t variant_count = 1;
  std::string label;  // variant label (or the scenario name)
  Json swept = Json::object();      // {"occlusion.accumulate_s": 5, ...}
  Json effective = Json::object();  // every setting as used, defaults included

  // Derived timeline [s]: rest, then visible motion, then the measured window.
  double occlusion_start_s() const { return rest_s + occlusion.accumulate_s; }
  double occlusion_end_s() const { return occlusion_start_s() + occlusion.window_s; }
  // A recorded motion runs over the replayed span of its recording.
  double duration_s() const {
    if (motion.type == MotionSpec::Type::kRecorded) return motion.recorded_span_s;
    return experiment == Experiment::kTracking ? occlusion_end_s() : rest_s;
  }
  std::optional<double> paper_value() const;  // this variant's published figure
};

// A Kalibr IMU file (imu.yaml as Kalibr's calibrators read it and `otsimu allan` writes it): the
// continuous-time noise densities in SI units, and the rate they were measured at.
//   accelerometer_noise_density [m/s^2/sqrt(Hz)]   accelerometer_random_walk [m/s^3/sqrt(Hz)]
//   gyroscope_noise_density [rad/s/sqrt(Hz)]       gyroscope_random_walk [rad/s^2/sqrt(Hz)]
//   update_rate [Hz] (optional)                    rostopic (optional, informative)
// Kalibr's own files carry all four densities; `otsimu allan --text gyro|accel` characterises one
// sensor and writes only its pair. So each pair (noise density + random walk) is optional but
// whole, and at least one must be there; a missing key of a pair, or any unknown key, is a
// ConfigError naming file:line:column.
struct KalibrImu {
  std::optional<double> accelerometer_noise_density;
  std::optional<double> accelerometer_random_walk;
  std::optional<double> gyroscope_noise_density;
  std::optional<double> gyroscope_random_walk;
  std::optional<double> update_rate;
  std::string rostopic;

  // Read: a pair is whole or absent, at least one is there. Written (`otsimu allan`): the pairs
  // measured, the topic, the rate; the units as comments.
  template <typename Archive>
  void Serialize(Archive* a) {
    const Range nonneg = Range::at_least(0);
    a->Visit(OTSIMU_NVP(accelerometer_noise_density).in(nonneg).noted("[m/s^2/sqrt(Hz)]"));
    a->Visit(OTSIMU_NVP(accelerometer_random_walk).in(nonneg).noted("[m/s^3/sqrt(Hz)]"));
    whole_pair(a, accelerometer_noise_density, accelerometer_random_walk, "accelerometer_noise_density",
               "accelerometer_random_walk");
    a->Visit(OTSIMU_NVP(gyroscope_noise_density).in(nonneg).noted("[rad/s/sqrt(Hz)]"));
    a->Visit(OTSIMU_NVP(gyroscope_random_walk).in(nonneg).noted("[rad/s^2/sqrt(Hz)]"));
    whole_pair(a, gyroscope_noise_density, gyroscope_random_walk, "gyroscope_noise_density", "gyroscope_random_walk");
    if (!accelerometer_noise_density && !gyroscope_noise_density)
      a->Fail("gyroscope_noise_density", "missing required key");
    a->Visit(OTSIMU_NVP(rostopic));
    a->Visit(OTSIMU_NVP(update_rate).in(Range::positive()));
  }

 private:
  template <typename Archive>
  static void whole_pair(Archive* a, const std::optional<double>& density, const std::optional<double>& walk,
                         const char* density_key, const char* walk_key) {
    if (density && !walk) a->Fail(walk_key, "missing required key");
    if (walk && !density) a->Fail(density_key, "missing required key");
  }
};
KalibrImu load_kalibr_imu(const std::filesystem::path& file);
// The file's YAML (KalibrImu::Serialize), numbers with `precision` significant digits (0: the
// shortest text that reads back), each unit as a comment.
std::string kalibr_imu_yaml(const KalibrImu& kalibr, int precision = 0);
// Copies the densities it has (and the rate, when given) into an IMU model; the other terms stay.
void apply_kalibr_imu(const KalibrImu& kalibr, sensors::ImuParams& params);

// One axis of a parameter grid, from the command line (`--grid KEY=V1,V2,...`): a dotted scenario
// key and its values as YAML scalars.
struct GridArg {
  std::string key;
  std::vector<std::string> values;
};
// Parses "KEY=V1,V2,..."; std::invalid_argument naming what is wrong.
GridArg parse_grid_arg(const std::string& text);

// Loads every variant of a scenario file. Throws ConfigError (file:line:column: key: message) on
// any error: unknown keys, wrong types, out-of-range values, inconsistent settings.
// A `grid:` mapping in the file ({dotted.key: [values...]}) and the `grid` arguments (which
// replace a file axis of the same key) expand each variant (or the file itself) into the
// cartesian product of their values, first axis slowest; each point is validated like any
// scenario, labelled "key=value ..." (after the variant's label) and records the values in
// `swept`. Grid points carry no paper figure. A missing (null) grid value is an error, and so is
// a file that expands to more than max_variants variants (checked before any is read); each
// grid value is read once on its own before the product, so a bad one is found in time linear in
// the values, not in the variants.
inline constexpr std::size_t kMaxScenarioVariants = 10000;
std::vector<Scenario> load_scenario(const std::filesystem::path& file, const std::vector<GridArg>& grid = {},
                                    std::size_t max_variants = kMaxScenarioVariants);

}  // namespace otsimu::bench
