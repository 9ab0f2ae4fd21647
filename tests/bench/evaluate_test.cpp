// bench/eval/evaluate: the metrics of one filter over one stream, from a hand-built error series.
// A scripted filter reports the reference rotated by a known error e(t) about a fixed axis, with
// a known covariance, so every metric has a value computed by hand here.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string_view>

#include "bench/eval/evaluate.hpp"
#include "fusion/so3.hpp"

using namespace otsimu;
using namespace otsimu::bench;

namespace {

constexpr TimeNs kMs = 1'000'000;
constexpr double kSigma = 0.05 * kRadPerDeg;      // the scripted orientation sigma per axis
constexpr double kBiasSigma = 0.01 * kRadPerDeg;  // the scripted bias sigma per axis
const Vec3 kAxis = Vec3::UnitX();                 // the error axis, across the tip direction (z)

// The error series [deg]: 1 deg before 2 s (outside the visible RMS span), 0.02 deg until the
// occlusion at 3 s, then 0.1 + 0.05 (t - 3) deg (boundaries in integer nanoseconds).
double error_deg(TimeNs t_ns) {
  if (t_ns < 2000 * kMs) return 1.0;
  if (t_ns < 3000 * kMs) return 0.02;
  return 0.1 + 0.05 * ns_to_s(t_ns - 3000 * kMs);
}

// The reference orientation: a slow turn, so that the error is measured against a moving truth.
Quat reference(TimeNs t_ns) { return so3::exp_quat(Vec3(0, 0, 0.1 * ns_to_s(t_ns))); }

class ScriptedFilter final : public Filter {
 public:
  std::string_view name() const override { return "scripted"; }
  void predict(const ImuSample& imu) override {
    ++diag_.predictions;
    if (imu.t_ns <= first_seen_ns_) first_seen_ns_ = imu.t_ns;
    if (imu.imu == ImuId::I2) t_ns_ = imu.t_ns;
  }
  void update(const OtsSample& ots) override {
    if (ots.t_ns <= first_seen_ns_) first_seen_ns_ = ots.t_ns;
    if (!ots.visible) {
      ++diag_.ots_occluded;
      return;
    }
    initialised_ = true;
    ++diag_.ots_accepted;
    diag_.last_nis = (diag_.ots_accepted % 2) ? 1.0 : 5.0;  // mean 3 over an even count
    diag_.last_nis_dof = 3;
  }
  FilterEstimate estimate() const override {
    FilterEstimate e;
    e.t_ns = t_ns_;
    e.initialised = initialised_;
    e.q_OM = so3::exp_quat(kAxis * error_deg(t_ns_) * kRadPerDeg) * reference(t_ns_);
    e.cov_theta_O = Mat3::Identity() * kSigma * kSigma;
    e.gyro_bias_I2 = Vec3(1e-4, 0, 0);
    e.cov_gyro_bias = Mat3::Identity() * kBiasSigma * kBiasSigma;
    return e;
  }
  const FilterDiagnostics& diagnostics() const override { return diag_; }
  TimeNs first_seen_ns() const { return first_seen_ns_; }

 private:
  TimeNs t_ns_ = 0;
  TimeNs first_seen_ns_ = std::numeric_limits<TimeNs>::max();
  bool initialised_ = false;
  FilterDiagnostics diag_;
};

// IMU1 and IMU2 every 10 ms over [0, 6] s; OTS every 50 ms, hidden over [3, 5) s except the
// frame at 4 s (an update inside the window, which the metrics must count).
sensors::SampleStream make_stream() {
  sensors::SampleStream s;
  for (TimeNs t = 0; t <= 6000 * kMs; t += 10 * kMs) {
    s.imu.push_back(ImuSample{t, ImuId::I1, Vec3::Zero(), Vec3(0, 0, kStandardGravity)});
    s.imu.push_back(ImuSample{t, ImuId::I2, Vec3::Zero(), Vec3(0, 0, kStandardGravity)});
  }
  for (TimeNs t = 0; t <= 6000 * kMs; t += 50 * kMs) {
    OtsSample o;
    o.t_ns = o.arrival_ns = t;
    o.visible = t < 3000 * kMs || t >= 5000 * kMs || t == 4000 * kMs;
    o.q_OM = reference(t);
    s.ots.push_back(o);
  }
  return s;
}

struct Fixture {
  sensors::SampleStream stream = make_stream();
  std::vector<sensors::StreamEvent> events = sensors::arrival_order(stream);
  EvaluationInputs in;
  Fixture() {
    in.stream = &stream;
    in.events = &events;
    in.window.tracking_start_ns = 1000 * kMs;
    in.window.occlusion_start_ns = 3000 * kMs;
    in.window.occlusion_end_ns = 5000 * kMs;
    in.window.visible_rms_s = 1.0;
    in.reference = [](TimeNs t, Quat& q) {
      q = reference(t);
      return true;
    };
    in.tip_dir_M = Vec3::UnitZ();
    in.instrument_length_m = 0.3;
    in.true_gyro_bias_at_occlusion = Vec3(1e-4 + 2.0 * kBiasSigma, 0, 0);  // 2 sigma off on one axis
  }
};

}  // namespace

TEST_CASE("evaluate_filter: the metrics of a hand-built error series are their hand-computed values",
          "[bench][evaluate]") {
  Fixture fx;
  ScriptedFilter f;
  const FilterRunMetrics m = evaluate_filter(f, fx.in);
  // Nothing at or before the tracking start reaches the filter.
  CHECK(f.first_seen_ns() == 1010 * kMs);
  CHECK(m.diagnostics.predictions == 2 * 500);  // both IMUs, 1.01 .. 6.00 s
  // Over [3, 5] s the error is 0.1 + 0.05 (t - 3) deg: slope 0.05, 0.2 deg at the end.
  CHECK(m.divergence_rate_deg_s == Approx(0.05).epsilon(1e-9));
  CHECK(m.end_error_deg == Approx(0.2).epsilon(1e-9));
  CHECK(m.end_rate_deg_s == Approx(0.1).epsilon(1e-9));
  // A 0.2 deg error across a 300 mm tip: the chord 2 L sin(e / 2).
  CHECK(m.tip_error_mm == Approx(2.0 * 300.0 * std::sin(0.1 * kRadPerDeg)).epsilon(1e-9));
  // The visible RMS over the last 1 s before the window only (the 1 deg before 2 s is outside).
  CHECK(m.rms_visible_deg == Approx(0.02).epsilon(1e-9));
  // NEES with P = sigma^2 I: (e / sigma)^2, at the last sample before the window and at its end.
  CHECK(m.nees_theta_start == Approx(std::pow(0.02 / 0.05, 2)).epsilon(1e-9));
  CHECK(m.nees_theta_end == Approx(std::pow(0.2 / 0.05, 2)).epsilon(1e-9));
  CHECK(m.nees_bias_start == Approx(4.0).epsilon(1e-9));
  // sqrt(trace P_bias) in O is rotation invariant: sqrt(3) sigma_b.
  CHECK(m.predicted_rate_deg_s == Approx(std::sqrt(3.0) * 0.01).epsilon(1e-9));
  // NIS: the updates after the tracking start, alternating 1 and 5.
  CHECK(m.nis_dof == 3);
  CHECK(m.nis_count == m.diagnostics.ots_accepted);
  CHECK(m.nis_count == 39 + 1 + 21);  // 1.05 .. 2.95 s, the frame at 4 s, 5.00 .. 6.00 s
  CHECK(m.nis_mean == Approx((31 * 1.0 + 30 * 5.0) / 61.0).epsilon(1e-12));
  CHECK(m.ots_used_in_window == 1);  // the frame at 4 s
  CHECK(m.diagnostics.ots_occluded == 39);
}

TEST_CASE("evaluate_filter: the trace grid and a reference with gaps", "[bench][evaluate]") {
  Fixture fx;
  // No reference over [2.5, 2.7) s: no error there, and the visible RMS is taken without it.
  fx.in.reference = [](TimeNs t, Quat& q) {
    if (t >= 2500 * kMs && t < 2700 * kMs) return false;
    q = reference(t);
    return true;
  };
  int observed = 0, without_reference = 0;
  const EstimateObserver observer = [&](TimeNs, const FilterEstimate& est, const Quat* ref) {
    CHECK(est.initialised);
    ++observed;
    if (!ref) ++without_reference;
  };
  ScriptedFilter f;
  FilterTrace trace;
  const FilterRunMetrics m = evaluate_filter(f, fx.in, &trace, observer);
  CHECK(observed == 500 - 5);  // every IMU2 sample after 1 s once initialised (by the frame after the 1.05 s sample)
  CHECK(without_reference == 20);
  CHECK(m.rms_visible_deg == Approx(0.02).epsilon(1e-9));
  // 10 Hz from 0.1 s after the tracking start to the end: 50 points.
  REQUIRE(trace.t_s.size() == 50);
  for (std::size_t k = 0; k < trace.t_s.size(); ++k) {
    INFO("k = " << k);
    CHECK(trace.t_s[k] == Approx(0.1 * static_cast<double>(k + 1)).margin(1e-9));
    const TimeNs t = fx.in.window.tracking_start_ns + s_to_ns(trace.t_s[k]);
    if (t >= 2500 * kMs && t < 2700 * kMs) {
      CHECK(std::isnan(trace.error_deg[k]));
      CHECK(std::isnan(trace.nees_theta[k]));
    } else {
      CHECK(trace.error_deg[k] == Approx(error_deg(t)).epsilon(1e-5));
      CHECK(trace.nees_theta[k] == Approx(std::pow(error_deg(t) / 0.05, 2)).epsilon(1e-4));
    }
    CHECK(trace.sigma_deg[k] == Approx(std::sqrt(3.0) * 0.05).epsilon(1e-6));
  }
  CHECK(trace.nis_dof == 3);
  // The NIS points: the mean of the updates since the previous point; none inside the window
  // but for the frame at 4 s.
  CHECK(std::isnan(trace.nis[25]));  // 3.6 s: no update since 3.5 s
  CHECK(trace.nis_count[25] == 0);
  CHECK(trace.nis_count[5] == 2);    // 1.6 s (before its own frame): the frames at 1.5 and 1.55 s
}

TEST_CASE("nees3 is x^T P^-1 x and NaN without a positive definite P", "[bench][evaluate]") {
  const Mat3 P = Vec3(1.0, 4.0, 9.0).asDiagonal();
  CHECK(nees3(Vec3(1, 2, 3), P) == Approx(1.0 + 1.0 + 1.0));
  CHECK(nees3(Vec3(2, 0, 0), P) == Approx(4.0));
  CHECK(std::isnan(nees3(Vec3(1, 0, 0), Mat3::Zero())));
  CHECK(std::isnan(nees3(Vec3(1, 0, 0), Mat3(Vec3(1.0, -1.0, 1.0).asDiagonal()))));
}
