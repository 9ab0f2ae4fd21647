#pragma once
// IMU error model (docs/DESIGN.md section 4): a MEMS gyroscope + accelerometer triad sampled at
// `rate_hz` from the 1 kHz truth.
//
// Per reading k, stamped t_k (the end of its sampling interval), each triad reports
//   y = Q( sat( (I + diag(s)) (I + A) x_k + b(t_k) + n_k ) )
// with
//   x_k   the truth averaged over (t_k - dt, t_k] (trapezoid over the truth samples; an
//         anti-aliased, integrating reading as real MEMS deliver; `average_over_interval`),
//         so a reading should be integrated over the interval that *ends* at its stamp;
//   s, A  scale-factor errors and axis misalignment (off-diagonal, small angles), fixed part plus
//         a per-run draw;
//   b(t)  bias = turn-on bias (fixed + per-run draw) + bias random walk + bias instability
//         (first-order Gauss-Markov) + a deterministic change (a step and a ramp);
//   n_k   white noise, sigma = noise_density / sqrt(dt);
//   sat   saturation at +-range, Q rounding to the quantisation step.
// Random walk steps are random_walk * sqrt(dt) per reading (Kalibr's convention).
//
// Noise densities use Kalibr's key names and units. Every random term has its own named
// sub-stream of the generator given to the model (see rng.hpp), so e.g. switching the
// accelerometer noise off does not change the gyro's numbers or the turn-on draws.
#include <cstdint>
#include <limits>
#include <string_view>
#include <vector>

#include "fusion/name_value.hpp"
#include "fusion/types.hpp"
#include "sim/sensors/rng.hpp"
#include "sim/sensors/truth.hpp"

namespace otsimu::sensors {

inline constexpr double kNoLimit = std::numeric_limits<double>::infinity();

// A deterministic bias change since start-up (the paper's motivation: the gyro bias measured at
// the start-up rest is no longer the bias later on). Added to the bias from step_time_s on, and a
// linear ramp from ramp_start_s to ramp_end_s (held constant after ramp_end_s).
struct BiasChange {
  double step_time_s = kNoLimit;   // when the step happens [s]; infinity = never
  Vec3 step = Vec3::Zero();        // step size [rad/s or m/s^2]
  double ramp_start_s = 0.0;       // [s]
  double ramp_end_s = kNoLimit;    // [s]
  Vec3 ramp_rate = Vec3::Zero();   // [rad/s^2 or m/s^3]

  Vec3 at(double t_s) const;
};

// Per-axis errors of one triad, in the triad's unit (rad/s for the gyro, m/s^2 for the
// accelerometer). The white-noise and random-walk densities live in ImuParams (Kalibr keys).
struct TriadErrors {
  Vec3 turn_on_bias = Vec3::Zero();        // fixed part of the turn-on bias
  Vec3 turn_on_bias_sigma = Vec3::Zero();  // per-run draw, 1 sigma per axis
  Vec3 bias_instability_sigma = Vec3::Zero();            // Gauss-Markov steady-state sigma
  Vec3 bias_instability_tau_s = Vec3::Constant(300.0);   // Gauss-Markov correlation time [s]
  Vec3 scale_factor = Vec3::Zero();         // fixed scale error (0.01 = +1 %)
  Vec3 scale_factor_sigma = Vec3::Zero();   // per-run draw, 1 sigma (fraction)
  Mat3 misalignment = Mat3::Zero();         // fixed, off-diagonal only [rad]; (i,j): axis i picks up true axis j
  double misalignment_sigma_rad = 0.0;      // per-run draw of each off-diagonal entry, 1 sigma
  // A fixed non-orthogonality: the symmetric part of the misalignment, (x,y) = (y,x) = [0],
  // (x,z) = (z,x) = [1], (y,z) = (z,y) = [2], added to `misalignment` [rad]. The antisymmetric part
  // is a rotation of the whole triad (the mounting); the symmetric part is what a motion
  // calibration measures apart from it (calib::GyroMapEstimate's U, `otsimu characterise`).
  Vec3 nonorthogonality = Vec3::Zero();
  Mat3 fixed_misalignment() const;  // misalignment + the symmetric matrix of nonorthogonality
  double quantisation = 0.0;                // LSB size; 0 = no quantisation
  double range = kNoLimit;                  // saturation at +-range; infinity = none
  BiasChange bias_change;                   // deterministic drift since start-up
};

// The YAML keys of one triad (`imu.gyro`, `imu.accel`): the gyro in deg/s (as the paper and
// datasheets state it), the accelerometer in m/s^2; stored in SI. A 3-vector may be written as one
// number for all three axes. "No limit" (infinity) is written as 0 for the range and as -1 for the
// times (a negative time: never).
template <typename Archive>
void serialize_triad(Archive* a, TriadErrors& e, bool gyro) {
  const double u = gyro ? kRadPerDeg : 1.0;
  const Range nonneg = Range::at_least(0);
  const auto nv = [](const char* name, auto* value) { return MakeNameValue(name, value); };
  a->Visit(nv(gyro ? "turn_on_bias_deg_s" : "turn_on_bias_m_s2", &e.turn_on_bias).unit(u).broadcast());
  a->Visit(nv(gyro ? "turn_on_bias_sigma_deg_s" : "turn_on_bias_sigma_m_s2", &e.turn_on_bias_sigma)
               .unit(u).broadcast().in(nonneg));
  a->Visit(nv(gyro ? "bias_instability_deg_s" : "bias_instability_m_s2", &e.bias_instability_sigma)
               .unit(u).broadcast().in(nonneg));
  a->Visit(nv("bias_instability_tau_s", &e.bias_instability_tau_s).broadcast().in(Range::positive()));
  a->Visit(nv("scale_factor", &e.scale_factor).broadcast().in(Range::between(-0.5, 0.5)));
  a->Visit(nv("scale_factor_sigma", &e.scale_factor_sigma).broadcast().in(nonneg));
  a->Visit(nv("misalignment_sigma_deg", &e.misalignment_sigma_rad).unit(kRadPerDeg, kDegPerRad).in(nonneg));
  a->Visit(nv("nonorthogonality", &e.nonorthogonality).in(Range::between(-0.5, 0.5)));
  a->Visit(nv(gyro ? "quantisation_deg_s" : "quantisation_m_s2", &e.quantisation).unit(u).in(nonneg));
  a->Visit(nv(gyro ? "range_deg_s" : "range_m_s2", &e.range).unit(u).none_as(0.0).in(nonneg));
  a->Visit(nv(gyro ? "bias_step_deg_s" : "bias_step_m_s2", &e.bias_change.step).unit(u).broadcast());
  a->Visit(nv("bias_step_time_s", &e.bias_change.step_time_s).none_as(-1.0));
  a->Visit(nv(gyro ? "bias_ramp_deg_s2" : "bias_ramp_m_s3", &e.bias_change.ramp_rate).unit(u).broadcast());
  a->Visit(nv("bias_ramp_start_s", &e.bias_change.ramp_start_s).in(nonneg));
  a->Visit(nv("bias_ramp_end_s", &e.bias_change.ramp_end_s).none_as(-1.0));
}

// Defaults: the paper's EBIMU-9DOFV2 where it says something (100 Hz; gyro 0.05 deg/s at
// 100 Hz), an InvenSense MPU-9250-class consumer MEMS datasheet elsewhere (EBIMU-class boards
// carry such 9-axis parts), and the paper's Table 2 for the accelerometer. Sources per field in
// the comments; see imu_model.cpp for how Table 2 constrains the accelerometer figures.
struct ImuParams {
  double rate_hz = 100.0;  // EBIMU-9DOFV2 output rate (paper, section 3)

  // Kalibr keys. Gyro white noise: the paper's 0.05 deg/s at 100 Hz is 0.005 deg/s/sqrt(Hz).
  double gyroscope_noise_density = 0.005 * kRadPerDeg;  // [rad/s/sqrt(Hz)] = 8.727e-5
  // Rate random walk. No datasheet gives it for this class; 2e-6 rad/s^2/sqrt(Hz)
  // (1.1e-4 deg/s per sqrt(s)) keeps the in-run drift over the paper's 5-20 s windows below the
  // divergence rates it measured (Table 4: 0.0033 deg/s after 20 s), as it must be for the paper's
  // figures to be possible.
  double gyroscope_random_walk = 2.0e-6;  // [rad/s^2/sqrt(Hz)]
  // MPU-9250 datasheet: accelerometer noise power spectral density 300 ug/sqrt(Hz).
  double accelerometer_noise_density = 300e-6 * kStandardGravity;  // [m/s^2/sqrt(Hz)] = 2.94e-3
  // Typical order for consumer MEMS (Kalibr/Allan figures of MPU-class parts are 1e-4..1e-3);
  // small against the calibration residuals of Table 2.
  double accelerometer_random_walk = 4.0e-4;  // [m/s^3/sqrt(Hz)]

  TriadErrors gyro = default_gyro();
  TriadErrors accel = default_accel();

  // Average the truth over each sampling interval (true) or take the truth at the stamp (false).
  bool average_over_interval = true;

  // A real rig's clock offset against the OTS (and the truth): every stamp is late by this much,
  // i.e. the sample of the true instant t is stamped t + clock_offset_s. The filters are not
  // told. 0 on the paper's rig.
  double clock_offset_s = 0.0;
  // Sample-time jitter of the host's stamps, 1 sigma: the reading is of its true instant, its
  // stamp is off by N(0, jitter) (kept in order: never at or before the previous stamp). From its
  // own sub-stream ("stamp"), so switching it on leaves every other number unchanged. 0 on the
  // paper's rig (EBIMU over USB-serial stamps by arrival: ~0.1-1 ms on a real host).
  double timestamp_jitter_s = 0.0;

  static TriadErrors default_gyro();
  static TriadErrors default_accel();
  // Every error term off (ideal sensor) at the given rate; tests switch terms on one by one.
  static ImuParams ideal(double rate_hz = 100.0);

  // Throws std::invalid_argument naming the field and value when a figure is out of range
  // (negative sigma, rate <= 0, tau <= 0, non-zero misalignment diagonal, range <= 0, NaN, ...).
  void validate() const;

  // The YAML keys (scenario `imu:`, `imu1:`, `imu2:`; Kalibr's names for the densities), SI units
  // but for the clock in ms. The rate at most 10 kHz: what the simulator samples from its truth.
  template <typename Archive>
  void Serialize(Archive* a) {
    const Range nonneg = Range::at_least(0);
    a->Visit(OTSIMU_NVP(rate_hz).in(Range::above_up_to(0, 10000)));
    a->Visit(OTSIMU_NVP(gyroscope_noise_density).in(nonneg));
    a->Visit(OTSIMU_NVP(gyroscope_random_walk).in(nonneg));
    a->Visit(OTSIMU_NVP(accelerometer_noise_density).in(nonneg));
    a->Visit(OTSIMU_NVP(accelerometer_random_walk).in(nonneg));
    a->Visit(OTSIMU_NVP(average_over_interval));
    a->Visit(MakeNameValue("clock_offset_ms", &clock_offset_s).unit(1e-3, 1e3).in(Range::between(-1000, 1000)));
    a->Visit(MakeNameValue("timestamp_jitter_ms", &timestamp_jitter_s).unit(1e-3, 1e3).in(Range::between(0, 100)));
    a->VisitMap("gyro", [&](auto* g) { serialize_triad(g, gyro, true); });
    a->VisitMap("accel", [&](auto* g) { serialize_triad(g, accel, false); });
  }
};

// What was drawn at turn-on for one run: the sensor's true errors (for tests and reports).
struct ImuTurnOn {
  Vec3 gyro_bias = Vec3::Zero();    // turn-on bias incl. the fixed part [rad/s]
  Vec3 accel_bias = Vec3::Zero();   // [m/s^2]
  Vec3 gyro_scale = Vec3::Zero();   // scale errors (fractions) incl. the fixed part
  Vec3 accel_scale = Vec3::Zero();
  Mat3 gyro_misalignment = Mat3::Zero();   // off-diagonal small angles [rad]
  Mat3 accel_misalignment = Mat3::Zero();

  // The full sensor matrices (I + diag(s)) (I + A): y = T x + b + n.
  Mat3 gyro_matrix() const;
  Mat3 accel_matrix() const;
};

// The true total additive bias b(t) of both triads at one reading.
struct ImuBiasSample {
  TimeNs t_ns = 0;
  Vec3 gyro_rad_s = Vec3::Zero();
  Vec3 accel_m_s2 = Vec3::Zero();
};

// What one IMU's readings are made of before its errors: the truth of its ImuId at each reading
// instant t_k = k / rate (k >= 1), averaged over the reading's interval (or taken at t_k). It
// depends on the truth and the sampling only, not on the run: the runner makes it once per
// variant and every Monte Carlo run draws its noise on top (ImuModel::simulate(ImuInputs)).
struct ImuInputs {
  std::vector<TimeNs> t_ns;
  std::vector<Vec3> omega;  // [rad/s], sensor frame
  std::vector<Vec3> f;      // specific force [m/s^2], sensor frame
};

class ImuModel {
 public:
  // Validates `params`; draws the turn-on errors from rng.child("turn_on"). Noise streams are
  // rng.child("gyro_noise"), ("accel_noise"), ("gyro_bias"), ("accel_bias").
  ImuModel(const ImuParams& params, ImuId id, Rng rng);

  // Back to the state right after turn-on: same draws, same noise sequence from the start.
  void reset();

  // Another recording of the same power-on session (e.g. the calibration before tracking): the
  // turn-on draws stay, the noise and bias-process streams become rng.child(session). An empty
  // name restores the default streams. Calls reset().
  void set_noise_session(std::string_view session);

  // One reading from the truth averaged over its interval (or taken at t_ns), in the sensor
  // frame: angular rate [rad/s] and specific force [m/s^2]. Advances the bias processes by one
  // sampling interval (the first call after reset() does not). `bias_out`, when given, receives
  // the true bias of this reading.
  ImuSample measure(TimeNs t_ns, const Vec3& omega_true, const Vec3& f_true,
                    ImuBiasSample* bias_out = nullptr);

  // Readings at t_k = k / rate_hz, k = 1, 2, ... while t_k lies within the truth (the first
  // interval (0, 1/rate] needs the truth from t = 0). The sampling period must be a whole
  // number of truth steps (throws std::invalid_argument otherwise, or when the truth does not
  // start at t = 0 or is not evenly spaced). Uses the truth of this model's ImuId.
  // Calls reset() first, so repeated calls give the same stream.
  std::vector<ImuSample> simulate(const TruthTrajectory& truth,
                                  std::vector<ImuBiasSample>* bias_out = nullptr);
  // The same from inputs made by inputs(truth) (identical readings).
  std::vector<ImuSample> simulate(const ImuInputs& inputs, std::vector<ImuBiasSample>* bias_out = nullptr);
  // The truth this model reads (its ImuId, rate and averaging), with simulate(truth)'s checks.
  ImuInputs inputs(const TruthTrajectory& truth) const;
  // Readings at the same instants t_k = k / rate_hz (k >= 1) that fall inside a static pose's
  // interval [start, end), of that pose's truth. Between poses no reading is taken, but the bias
  // processes run on: the skipped intervals are one exact step each (skip_intervals), so the
  // stream is a draw from the same process as a dense simulate() of the whole sequence (not the
  // same numbers). Calls reset() first.
  std::vector<ImuSample> simulate_static(const StaticTruth& truth, std::vector<ImuBiasSample>* bias_out = nullptr);

  // Advances the bias processes over `intervals` sampling intervals without a reading, in one
  // exact step: the random walk by K sqrt(m dt) w, the Gauss-Markov part by phi^m and
  // sigma sqrt(1 - phi^2m) w. Draws the same six normals per triad as one interval does.
  void skip_intervals(std::int64_t intervals);

  const ImuParams& params() const { return params_; }
  ImuId id() const { return id_; }
  const ImuTurnOn& turn_on() const { return turn_on_; }
  TimeNs period_ns() const { return period_ns_; }

 private:
  Vec3 apply_triad(const TriadErrors& e, const Mat3& T, const Vec3& bias, double white_sigma, const Vec3& x,
                   NormalStream& noise) const;

  // The bias processes' step over m sampling intervals (m = 1 for every reading): random-walk
  // increment sigma and Gauss-Markov decay and innovation sigma per axis. Computed once per m,
  // not per reading (an exp and two square roots per axis).
  struct BiasStep {
    double rw_sigma = 0.0;
    Vec3 phi = Vec3::Ones();
    Vec3 gm_sigma = Vec3::Zero();
    static BiasStep over(double random_walk, const TriadErrors& e, double dt_s);
    void apply(Vec3& rw, Vec3& gm, NormalStream& normals) const;
  };

  ImuParams params_;
  ImuId id_;
  Rng rng_;
  Rng noise_root_;  // rng_, or rng_.child(session)
  ImuTurnOn turn_on_;
  Mat3 gyro_T_ = Mat3::Identity();
  Mat3 accel_T_ = Mat3::Identity();
  TimeNs period_ns_ = 0;
  double dt_s_ = 0.0;
  BiasStep gyro_step_, accel_step_;  // over one sampling interval

  // Run state (reset()).
  NormalStream gyro_noise_, accel_noise_, gyro_bias_rng_, accel_bias_rng_, stamp_rng_;
  TimeNs last_stamp_ns_ = 0;
  bool first_stamp_ = true;
  Vec3 gyro_rw_ = Vec3::Zero(), accel_rw_ = Vec3::Zero();
  Vec3 gyro_gm_ = Vec3::Zero(), accel_gm_ = Vec3::Zero();
  bool first_ = true;
};

}  // namespace otsimu::sensors
