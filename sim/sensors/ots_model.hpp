#pragma once
// Optical tracking system model (docs/DESIGN.md section 4), Polaris-Vicra-like: 20 Hz frames, noise
// made the way a real OTS makes it (fiducial localisation error on each sphere centre, larger
// along the viewing axis, then the rigid fit of the known marker geometry), or plain pose noise;
// latency and timestamp jitter; measurement volume, drop-outs, scheduled windows and line of
// sight (occlusion.hpp).
//
// Frames: O is the OTS frame with +z along the viewing axis (as the simulator builds it).
// Exposure instants t_k = phase_s + k / rate_hz within the truth's time span; the pose is that of
// the truth at t_k (interpolated when t_k falls between truth samples). Hidden frames are kept
// with visible = false and the pose fields at their defaults (identity, zero), so the stream
// says when the tracker looked and did not see.
//
// The default FLE, and what it implies. For a rigid fit of N fiducials s_i (centred, in O) with
// independent errors e_i ~ N(0, Sigma_F), the first-order orientation error is
//   dtheta_O = M^-1 sum_i s_i x e_i,  M = sum_i [s_i]x^T [s_i]x = sum_i (|s_i|^2 I - s_i s_i^T),
//   Cov(dtheta_O) = M^-1 (sum_i [s_i]x Sigma_F [s_i]x^T) M^-1   (= sigma^2 M^-1 when isotropic),
// and the marker origin's error is dp = mean(e_i) + [c]x dtheta_O with c = R_OM * mean(r_i).
// In the paper's set-up (analytic_trajectory.hpp: NDI 8700339 marker facing the camera 1 m away,
// long axis horizontal, stage axis vertical, perpendicular to the viewing axis) a rotation about
// the stage axis moves the spheres along the viewing axis only, so its noise is set by the axial
// FLE alone: sigma_theta = sigma_axial * sqrt(M_xx / det M_2x2) = sigma_axial / 62.31 mm. The
// Vicra's 0.12 deg about the stage axis thus needs sigma_axial = 0.1305 mm; we take 0.13 mm
// (0.1195 deg). The lateral FLE is a third of it, 0.043 mm, as measured for Polaris trackers
// (Wiles et al. 2008: FLE about 3x larger along the viewing axis). Resulting 1-sigma noise in that
// pose: orientation 0.143 / 0.1195 / 0.030 deg about x_O / y_O (stage) / z_O; marker-origin
// position 0.022 / 0.031 / 0.110 mm along x_O / y_O / z_O (0.117 mm 3D RMS), below the Vicra's
// 0.25 mm RMS, which is a volumetric accuracy (bias included), not frame-to-frame noise.
// predicted_covariance() gives these figures for any pose.
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "fusion/types.hpp"
#include "sim/sensors/occlusion.hpp"
#include "sim/sensors/rng.hpp"
#include "sim/sensors/truth.hpp"

namespace otsimu::sensors {

enum class OtsNoiseMode : std::uint8_t {
  fiducial,  // FLE on each sphere centre, then the rigid fit (default)
  pose,      // plain noise on the reported orientation and position
};

struct OtsParams {
  double rate_hz = 20.0;  // Polaris Vicra frame rate (paper, section 3)
  double phase_s = 0.0;   // first exposure instant [s]
  OtsNoiseMode mode = OtsNoiseMode::fiducial;

  // Fiducial mode: FLE per sphere centre, 1 sigma per axis, in O (see the derivation above).
  double fle_lateral_sigma_m = 0.043e-3;  // along x_O and y_O [m]
  double fle_axial_sigma_m = 0.13e-3;     // along the viewing axis z_O [m]

  // Pose mode: the Vicra's figures applied directly. Orientation: rotation vector noise in O,
  // 0.12 deg per axis (1 sigma). Position: 0.25 mm 3D RMS, i.e. 0.25 / sqrt(3) mm per axis.
  double pose_orientation_sigma_deg = 0.12;
  double pose_position_sigma_mm = 0.25 / 1.7320508075688772;

  // Timing. arrival_ns = exposure + latency + transport jitter (>= 0, and never earlier than
  // the previous frame's arrival: trackers deliver in order). t_ns is the reported exposure
  // stamp: the true instant plus `timestamp_jitter_s` noise (the pose is that of the true instant).
  // The Vicra's latency is not in the paper; 30 ms is an assumption of the usual order.
  double latency_s = 0.030;
  double arrival_jitter_s = 0.001;    // 1 sigma
  double timestamp_jitter_s = 0.0;    // 1 sigma

  // A real rig's errors beyond the still-marker noise (all 0 on the paper's rig):
  // - motion blur: the FLE (or the pose noise) grows with the marker's angular speed |w| during
  //   the exposure, sigma(w) = sigma (1 + motion_noise_per_rad_s |w|) (issue 11's replay measures
  //   this growth on BROAD: the OTS share of the residuals rises with the speed);
  // - outliers: with this probability per frame that sees all four spheres, two spheres' centres
  //   are matched to each other's model points (a wrong correspondence) and the fit reports the
  //   wrong pose it gives, still "visible" -- a filter must gate it;
  // - three-sphere poses: with this probability per such frame, one sphere (chosen at random) is
  //   not used, and the pose comes from the other three (noisier, spheres_seen = 3).
  // Their draws come from their own sub-stream ("outliers", 3 uniforms per frame), so switching
  // them on leaves every other number of a run unchanged.
  double motion_noise_per_rad_s = 0.0;
  double outlier_probability = 0.0;
  double three_sphere_probability = 0.0;
  // - a correlated orientation error: a marker fit's error is a smooth function of where the
  //   marker is in the camera's volume (calibration residuals, sphere-centre bias with the viewing
  //   angle), so a moving marker carries it along. Modelled in time, per axis in O, as a
  //   first-order Gauss-Markov process of steady-state sigma correlated_sigma_rad and correlation
  //   time correlated_tau_s, stepped at every exposure and applied to the visible frames'
  //   orientation, R_reported = Exp(e) R_noisy. `otsimu characterise` fits it from the gyro-OTS
  //   disagreement in motion (fusion/characterisation/disagreement.hpp). Its draws come from its
  //   own sub-stream ("correlated", 3 normals per frame, only when sigma > 0).
  double correlated_sigma_rad = 0.0;
  double correlated_tau_s = 1.0;

  OcclusionParams occlusion;  // windows, drop-outs, measurement volume

  // Throws std::invalid_argument naming the field and value.
  void validate() const;
};

// Predicted first-order covariance of the reported pose's error, for a marker at (q_OM, p_OM_O)
// fitted from the spheres in `seen_mask`. Orientation error in O: R_reported = Exp(dtheta_O)
// R_true; position error dp_O = p_reported - p_true. A filter's measurement noise R can be built
// from it. In pose mode the figures are the pose sigmas (independent of the pose).
struct OtsCovariance {
  Mat3 theta_O = Mat3::Zero();  // Cov(dtheta_O) [rad^2]
  Mat3 p_O = Mat3::Zero();      // Cov(dp_O) [m^2]
  Mat3 theta_p = Mat3::Zero();  // E[dtheta_O dp_O^T] [rad m]
};

// The FLE is taken as independent of depth, so p_OM_O does not enter yet (it is in the signature
// for a depth-dependent FLE). Throws std::invalid_argument when fewer than 3 spheres are in the
// mask or they are collinear.
OtsCovariance predicted_covariance(const OtsParams& params, const RigGeometry& rig, const Quat& q_OM,
                                   const Vec3& p_OM_O, std::uint8_t seen_mask = 0xF);

// Least-squares rigid fit (Kabsch/Horn via SVD, proper rotation enforced): the R, t minimising
// sum_i |measured_O_i - (R model_M_i + t)|^2. ok == false when fewer than 3 points are given or
// they are (nearly) collinear; then R and t are not meaningful.
struct RigidFit {
  Quat q = Quat::Identity();
  Vec3 t = Vec3::Zero();
  double rms_m = 0.0;  // RMS of the fit residuals (NDI reports this as the tool's error value)
  bool ok = false;
};
RigidFit fit_rigid(std::span<const Vec3> model_M, std::span<const Vec3> measured_O);

// The pose of the truth at t_ns: nearest sample when on the grid, otherwise interpolated
// (slerp for rotations, linear for positions; the line-of-sight mask from the nearer sample).
// Clamped to the ends. Throws std::invalid_argument for an empty trajectory.
TruthSample truth_at(const TruthTrajectory& truth, TimeNs t_ns);

class OtsModel {
 public:
  // Validates. Sub-streams of `rng`: "noise" (FLE or pose noise: a fixed 12 normals per frame,
  // drawn for every frame, hidden or not), "timing" (2 normals per frame), "dropout", "outliers",
  // "correlated".
  OtsModel(const OtsParams& params, Rng rng);
  void reset();

  struct Frame {
    OtsSample sample;
    OtsHidden reason = OtsHidden::visible;
    double fit_rms_m = 0.0;  // fiducial mode: residual RMS of the rigid fit
    bool outlier = false;    // a wrong sphere correspondence made this pose (the tracker cannot tell)
  };

  // One frame exposed at the truth sample's time, with that sample's pose and LOS mask.
  Frame measure(const TruthSample& at_exposure, const RigGeometry& rig);

  // All frames of the truth's span. `reasons`, when given, gets one entry per frame. Calls
  // reset() first, so repeated calls give the same stream.
  std::vector<OtsSample> simulate(const TruthTrajectory& truth, std::vector<OtsHidden>* reasons = nullptr);
  // The frames whose exposure instants (the same grid as simulate()) fall inside a static pose's
  // interval [start, end), each of that pose's truth. Calls reset() first.
  std::vector<OtsSample> simulate_static(const StaticTruth& truth, std::vector<OtsHidden>* reasons = nullptr);

  const OtsParams& params() const { return params_; }

 private:
  // Exposure instants t_k = phase_s + k / rate_hz, each rounded to the nanosecond independently,
  // and the first k whose instant is at or after t_ns.
  TimeNs exposure_ns(double k) const;
  double first_exposure_index(TimeNs t_ns) const;

  OtsParams params_;
  Rng rng_;
  OcclusionModel occlusion_;
  Rng noise_, timing_, outliers_, correlated_;
  Vec3 correlated_error_ = Vec3::Zero();  // the Gauss-Markov orientation error at the last exposure
  TimeNs last_exposure_ns_ = 0;
  bool any_exposure_ = false;
  TimeNs last_arrival_ns_ = 0;
  bool any_arrival_ = false;
};

}  // namespace otsimu::sensors
