#pragma once
// A scenario: one YAML file (schema in scenarios/README.md), loaded strictly and immutable after
// loading. A file with `variants:` becomes one Scenario per variant, in file order; each carries
// its label, the values it sweeps and the effective settings (defaults filled in) for the report.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "bench/io/json.hpp"
#include "fusion/filters/noise.hpp"
#include "fusion/types.hpp"
#include "sim/sensors/imu_model.hpp"

namespace otsimu::bench {

enum class Experiment { kTracking, kCalibration };

// The stage's motion after the start-up rest (platter angle about the vertical).
struct MotionSpec {
  enum class Type { kStatic, kSine, kRamp, kSteps };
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
};

// Where the OTS camera stands: its position and the point its viewing axis (+z of O) aims at,
// both in the world [m].
struct OtsPlacement {
  Vec3 position_m = Vec3(-0.965926, 0.0, 1.373819);  // models/testbed.xml default: 1 m, 15 deg up
  Vec3 look_at_m = Vec3(0.0, 0.0, 1.115);             // the gimbal centre (marker centroid)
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
  bool enforce_volume = true;
  OtsPlacement placement;                  // while tracking
  std::optional<OtsPlacement> calibration_placement;  // while calibrating (default: the same)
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
};

// The occluder: piecewise-linear positions (t [s], x, y, z [m]) in the world.
struct HandSpec {
  std::vector<std::pair<double, Vec3>> path;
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
};

// The variance multipliers of NoiseTuning by their YAML names (`filters[i].tuning.<key>` and
// `tuning.<filter>.<key>`), in declaration order; `otsimu tune` searches over these names.
struct NoiseTuningKey {
  const char* name;
  double NoiseTuning::*field;
};
std::span<const NoiseTuningKey> noise_tuning_keys();

struct PaperFigure {
  std::string table;           // e.g. "4"
  std::string what;            // e.g. "divergence rate [deg/s]"
  std::vector<double> values;  // one per variant, in the file's variant order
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
  double duration_s() const {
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
};
KalibrImu load_kalibr_imu(const std::filesystem::path& file);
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
// `swept`. Grid points carry no paper figure.
std::vector<Scenario> load_scenario(const std::filesystem::path& file, const std::vector<GridArg>& grid = {});

}  // namespace otsimu::bench
