#pragma once
// The trocar study (issue 17, docs/trocar.md): the instrument's tip through occlusion with the
// port constraint. A Monte Carlo over runs of the analytic MIS scene (sim/sensors/mis_motion.hpp):
// visible_s seen by the OTS, then occluded_s hidden while the surgeon keeps moving; three
// estimates of the tip through the window:
//   constrained    EskfPositionFilter with the port constraint (the port from the online least
//                  squares of the visible shaft lines)
//   double_integration  the same filter with the constraint off (IMU double integration)
//   depth_frozen   the orientation-only eskf, tip = port + d_est * depth at the last visible frame
// Its scenario file is its own, read strictly (unknown keys are errors naming file:line:col):
//   seed, runs, visible_s, occluded_s, scene: {...}, imu: {ImuParams keys}, ots: {OtsSpec keys},
//   filter: {...}; see scenarios/README.md ("Trocar scenarios").
// A second mode replays a real pivot recording (poses only) with injected occlusion windows: the
// constraint alone (the tip held at the port) against the recording's own pivot residual.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "bench/io/json.hpp"
#include "bench/scenario/scenario.hpp"
#include "fusion/types.hpp"
#include "sim/sensors/imu_model.hpp"
#include "sim/sensors/mis_motion.hpp"
#include "sim/testbed.hpp"
#include "sim/truth_recorder.hpp"

namespace otsimu::bench {

struct TrocarSceneSpec {
  Vec3 port_mm = Vec3(0.0, 150.0, 1000.0);  // in O (x right, y down, z along the view)
  double pivot_amplitude_deg = 15.0;        // both pivot angles
  double pivot_a_period_s = 3.1, pivot_b_period_s = 4.3;
  double roll_amplitude_deg = 10.0, roll_period_s = 5.3;
  double insertion_min_mm = 50.0, insertion_max_mm = 150.0, insertion_period_s = 6.0;
  double breathing_amplitude_mm = 0.0, breathing_period_s = 4.0;
  Vec3 breathing_dir = Vec3(0, 1, 0);  // normalised on reading
  double shaft_length_mm = 300.0;

  template <typename Archive>
  void Serialize(Archive* a) {
    const Range pos = Range::positive(), nonneg = Range::at_least(0);
    a->Visit(OTSIMU_NVP(port_mm));
    a->Visit(OTSIMU_NVP(pivot_amplitude_deg).in(Range::between(0, 60)));
    a->Visit(OTSIMU_NVP(pivot_a_period_s).in(pos));
    a->Visit(OTSIMU_NVP(pivot_b_period_s).in(pos));
    a->Visit(OTSIMU_NVP(roll_amplitude_deg).in(Range::between(0, 90)));
    a->Visit(OTSIMU_NVP(roll_period_s).in(pos));
    a->Visit(OTSIMU_NVP(insertion_min_mm).in(nonneg));
    a->Visit(OTSIMU_NVP(insertion_max_mm).in(nonneg));
    a->Visit(OTSIMU_NVP(insertion_period_s).in(pos));
    a->Visit(OTSIMU_NVP(breathing_amplitude_mm).in(Range::between(0, 50)));
    a->Visit(OTSIMU_NVP(breathing_period_s).in(pos));
    a->Visit(OTSIMU_NVP(breathing_dir));
    a->Visit(OTSIMU_NVP(shaft_length_mm).in(Range::between(50, 1000)));
    if (breathing_dir.norm() < 1e-9) a->Fail("breathing_dir", "must not be zero");
    if (insertion_min_mm > insertion_max_mm) a->Fail("insertion_max_mm", "must be >= insertion_min_mm");
    if (insertion_max_mm >= shaft_length_mm) a->Fail("insertion_max_mm", "must be below shaft_length_mm");
  }
};

struct TrocarFilterSpec {
  double model_sigma_mm = 0.1;        // constraint noise per axis
  double interval_s = 0.01;           // constraint at most every interval (0: every IMU2 sample)
  double port_motion_sigma_mm = -1.0;  // < 0: from the scene's breathing (amplitude / sqrt 2)
  double port_motion_tau_s = -1.0;     // < 0: breathing period / (2 pi)
  double initial_accel_bias_sigma_m_s2 = 0.8;
  // The port's motion along the scene's breathing_dir only (the body's normal taken as known);
  // false: isotropic.
  bool port_motion_along_breathing = false;
  // The port follows a sine at the scene's breathing period, fitted to the lines while visible
  // (PortConstraintOptions::port_motion_period_s), with periodic_residual_sigma_mm of
  // Gauss-Markov motion beside it (what the sine leaves; 0: the simulated breath is a pure sine);
  // the port_motion_* figures hold when the fit is not conditioned.
  bool port_motion_periodic = false;
  double periodic_residual_sigma_mm = 0.0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit(OTSIMU_NVP(model_sigma_mm).in(Range::positive()));
    a->Visit(OTSIMU_NVP(interval_s).in(Range::between(0, 1)));
    a->Visit(OTSIMU_NVP(port_motion_sigma_mm).in(Range::at_least(-1)));
    a->Visit(OTSIMU_NVP(port_motion_tau_s).in(Range::at_least(-1)));
    a->Visit(OTSIMU_NVP(initial_accel_bias_sigma_m_s2).in(Range::positive()));
    a->Visit(OTSIMU_NVP(port_motion_along_breathing));
    a->Visit(OTSIMU_NVP(port_motion_periodic));
    a->Visit(OTSIMU_NVP(periodic_residual_sigma_mm).in(Range::at_least(0)));
  }
};

struct TrocarScenario {
  // What hides the marker from visible_s to visible_s + occluded_s: `scheduled`, the OTS reports
  // nothing then; or `hand`, the surgeon's other hand passes in front of the marker in
  // models/mis.xml and the OTS loses it by line of sight (sim/mis_scene.hpp).
  enum class Occluder { kScheduled, kHand };
  static constexpr std::pair<std::string_view, Occluder> kOccluderNames[] = {{"scheduled", Occluder::kScheduled},
                                                                            {"hand", Occluder::kHand}};
  std::uint64_t seed = 1;
  int runs = 20;
  double visible_s = 10.0;
  double occluded_s = 5.0;
  Occluder occluder = Occluder::kScheduled;
  double target_end_rms_mm = 1.0;  // the target for the constrained tip at the window's end
  double target_port_mm = 0.5;     // and for the port after the visible phase
  TrocarSceneSpec scene;
  sensors::ImuParams imu;  // IMU2 on the handle and IMU1 on the OTS
  OtsSpec ots;             // pose or fiducial noise, rate, latency; placement keys are not used (the scene is set in O)
  TrocarFilterSpec filter;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit(OTSIMU_NVP(seed));
    a->Visit(OTSIMU_NVP(runs).in(Range::between(1, 100000)));
    a->Visit(OTSIMU_NVP(visible_s).in(Range::between(1, 600)));
    a->Visit(OTSIMU_NVP(occluded_s).in(Range::between(0.1, 600)));
    a->Visit(OTSIMU_NVP(occluder).names(kOccluderNames));
    a->Visit(OTSIMU_NVP(target_end_rms_mm).in(Range::positive()));
    a->Visit(OTSIMU_NVP(target_port_mm).in(Range::positive()));
    a->Visit(OTSIMU_NVP(scene));
    a->Visit(OTSIMU_NVP(imu));
    a->Visit(OTSIMU_NVP(ots));
    a->Visit(OTSIMU_NVP(filter));
  }
};

// Reads and validates (ConfigError naming file:line:col and the key); `effective`, when given,
// receives every setting as used, defaults included.
TrocarScenario load_trocar_scenario(const std::filesystem::path& file, Json* effective = nullptr);
sensors::MisScene mis_scene(const TrocarScenario& s);

inline constexpr int kTrocarMethods = 3;
inline constexpr const char* kTrocarMethodNames[kTrocarMethods] = {"constrained", "double_integration", "depth_frozen"};

// One method through one run's window, at every IMU2 sample of the window.
struct TrocarTrace {
  std::vector<double> err_m;     // |tip_est - tip_true|
  std::vector<double> sigma_m;   // sqrt(trace(cov_tip)) (NaN where the method has none)
  std::vector<double> nees;      // tip NEES, 3 dof (NaN where none)
  double orientation_err_end_deg = 0.0;
};

struct TrocarRun {
  std::uint64_t run = 0;
  TrocarTrace methods[kTrocarMethods];
  // The constrained filter's port when set (the first hidden frame) against the true port then,
  // the sqrt(trace) of its covariance and its NEES (3 dof); NaN when it was never set.
  double port_err_m = std::numeric_limits<double>::quiet_NaN();
  double port_sigma_m = std::numeric_limits<double>::quiet_NaN();
  double port_nees = std::numeric_limits<double>::quiet_NaN();
  double depth_change_m = 0.0;    // |depth(end) - depth(last visible)|: what depth_frozen misses
  // OTS frames in [visible_s, visible_s + occluded_s), those of them hidden, and hidden frames
  // outside it (line of sight, with the hand: its slide in and out, the instrument's own parts).
  int window_frames = 0, window_hidden = 0, outside_hidden = 0;
};

// The state of the constrained filter at one IMU2 sample, for clips (run_trocar_once's `states`).
struct TrocarState {
  TimeNs t_ns = 0;
  Quat q_OM = Quat::Identity();
  Vec3 tip_O = Vec3::Zero();
  bool port_set = false;
  Vec3 port_O = Vec3::Zero();
  bool visible = false;  // the OTS's last frame saw the marker
};

struct TrocarStudy {
  TrocarScenario scenario;
  std::vector<double> t_s;        // window times from the occlusion start [s]
  std::vector<TrocarRun> runs;
};

// The error covariance [rad^2] of the gravity direction in O that an accelerometer with these
// scale and misalignment errors (not calibrated; fixed parts counted as spread) gives at rest when
// mounted at R_OI1 (Eq. 1-2): across gravity, rank 2. The position filter's prior on its gravity
// states (EskfPositionOptions::gravity_dir_cov_O).
Mat3 gravity_dir_covariance(const sensors::TriadErrors& accel, const Quat& q_OI1, const Vec3& gravity_dir_O);

// The scene's truth (analytic, sensors::make_mis_trajectory) over the study's span; with the hand
// as occluder, each sample's sphere_visible_mask from models/mis.xml's line of sight.
TruthTrajectory trocar_truth(const TrocarScenario& s);
// The hand's pass for the scenario (in front of the marker over the window), in models/mis.xml's
// world for the OTS where the model puts it; empty for a scheduled window.
std::vector<sim::HandWaypoint> trocar_hand(const TrocarScenario& s, const sim::Testbed& mis);

// `states`, when given, receives the constrained filter's state at every IMU2 sample.
TrocarRun run_trocar_once(const TrocarScenario& s, const TruthTrajectory& truth, std::uint64_t run,
                          std::vector<TrocarState>* states = nullptr);
TrocarStudy run_trocar(const TrocarScenario& s, int runs, int threads,
                       const std::function<void(int, int)>& progress = {}, const std::function<bool()>& stop = {});

// The pivot-recording replay: a pose stream turning about a fixed point, occlusion windows of
// hidden_s every hidden_s + visible_s (the first after visible_s). The tip offset and the pivot
// come from the visible poses only (`otsimu pivot`'s least squares); in a window the
// constraint-only tip is that pivot (no IMU: the port is where the tip is held), compared with the
// hidden frames' own tip p_OM + R_OM p_MT_M.
struct PivotReplay {
  std::string source;
  std::size_t poses = 0, hidden_poses = 0, windows = 0;
  double visible_s = 0, hidden_s = 0;
  double full_rms_residual_m = 0.0;     // the whole recording's pivot fit, per component (1.838 mm)
  double visible_rms_residual_m = 0.0;  // the visible poses' fit
  double hidden_rms_component_m = 0.0;  // constraint-only tip error in the windows, per component
  double hidden_rms_3d_m = 0.0, hidden_p95_3d_m = 0.0, hidden_max_3d_m = 0.0;
  Vec3 p_MT_M = Vec3::Zero(), p_OP_O = Vec3::Zero();
};
PivotReplay replay_pivot_constraint(const std::vector<OtsSample>& poses, double visible_s, double hidden_s,
                                    std::string source);

}  // namespace otsimu::bench
