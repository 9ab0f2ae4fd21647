// The conformance suite of the filters behind fusion/filter.hpp: one tester applied to every
// filter, as manif applies one to every Lie group (test/common_tester.h). A filter joins it with
// one line: a case struct below (how to configure it) listed in OTSIMU_CONFORMING_FILTERS.
//
// Every case checks what fusion/filter.hpp promises of all filters:
//   - samples older than or equal to the last of their stream are rejected and counted (never
//     thrown), and leave no trace in the state;
//   - a non-finite gyro, accelerometer or OTS value is dropped and counted as a numerical repair;
//     the state stays finite and the filter healthy;
//   - no heap allocation per predict / update / estimate step;
//   - the orientation error convention R_true = Exp(dtheta_O) R_est, dtheta_O in the OTS frame,
//     with cov_theta_O its covariance;
//   - on data whose noise matches the filter's model, the mean orientation NEES lies in its 95%
//     chi-square band (or the case says, in the test output, why a filter is exempt).
// The filters define no limit on the gap between samples; a long gap is checked to keep the state
// finite and the covariance from shrinking.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Cholesky>

#include "fusion/filters/chi2.hpp"
#include "fusion/filters/filters.hpp"
#include "synthetic_stream.hpp"
#include "tests/support/counting_allocator.hpp"

using namespace otsimu;
using namespace otsimu::testing;

namespace {

// ---- The filters under test ----------------------------------------------------------------
// kName: the make_filter name; config(): its settings for a synthetic stream (matched noise);
// kReplacesOrientation: a visible OTS frame replaces the orientation (gain I) instead of a
// Kalman update; kNoNeesVisible / kNoNeesOccluded: why the NEES band is not checked while the
// marker is visible / occluded (nullptr: checked).
struct CaseBase {
  static FilterConfig config(const SyntheticOptions& o) {
    FilterConfig c = matching_config(o);
    c.eskf.tilt.misalignment_sigma_rad = 0.0;  // perfect synthetic calibration: no floor needed
    return c;
  }
  static constexpr bool kReplacesOrientation = false;
  static constexpr const char* kNoNeesVisible = nullptr;
  static constexpr const char* kNoNeesOccluded = nullptr;
};

struct Paper : CaseBase {
  static constexpr const char* kName = "paper";
  // Measured (30 runs): ~40 at 5 s, ~15 at 10 s, ~17 after 4 s hidden.
  static constexpr const char* kNoNeesVisible =
      "its P covers only the gyro's white noise (paper_filter.hpp, reading 2: the paper's state has no "
      "bias): the start-up bias error, then the least squares' residual bias, is not in it by design";
  static constexpr const char* kNoNeesOccluded =
      "its Q has no gyro-bias term (paper_filter.hpp, reading 2): while occluded the error grows as "
      "db t and P only as sigma_g^2 t, so its NEES leaves the band by design";
};
struct Eskf : CaseBase {
  static constexpr const char* kName = "eskf";
};
struct EskfScale : CaseBase {
  static constexpr const char* kName = "eskf";
  static FilterConfig config(const SyntheticOptions& o) {
    FilterConfig c = CaseBase::config(o);
    c.eskf.estimate_gyro_scale = true;
    return c;
  }
};
struct EskfMounting : CaseBase {
  static constexpr const char* kName = "eskf";
  static FilterConfig config(const SyntheticOptions& o) {
    FilterConfig c = CaseBase::config(o);
    c.eskf.estimate_gyro_misalignment = true;  // implies the scale states
    return c;
  }
};
// A real rig's options: mounting states, robust and adaptive OTS updates, rate-dependent noise.
struct EskfRealRig : CaseBase {
  static constexpr const char* kName = "eskf";
  static FilterConfig config(const SyntheticOptions& o) {
    FilterConfig c = EskfMounting::config(o);
    c.eskf.robust_probability = 0.99;
    c.eskf.adaptive_ots_noise = true;
    c.noise.gyroscope_noise_per_rad_s = 1e-3;
    c.noise.ots_orientation_sigma_per_rad_s = 1e-3;
    return c;
  }
  // Its rate-dependent noise terms are not in the synthetic stream: it over-covers a little, still
  // inside the band (measured mean NEES 2.5, 3.0, 2.8 at the three checkpoints).
};
struct Gyro : CaseBase {
  static constexpr const char* kName = "gyro";
  static constexpr bool kReplacesOrientation = true;
};

#define OTSIMU_CONFORMING_FILTERS Paper, Eskf, EskfScale, EskfMounting, EskfRealRig, Gyro

template <class C>
std::unique_ptr<Filter> make(const SyntheticOptions& o, const FusionCalibration& cal) {
  return make_filter(C::kName, C::config(o), cal);
}

// ---- Helpers ---------------------------------------------------------------------------------

std::vector<Event> events_of(const SyntheticOptions& o) {
  std::vector<Event> events;
  generate(o, [&](const Event& e) { events.push_back(e); });
  return events;
}

// Every field of the estimate, bit for bit.
bool same_estimate(const FilterEstimate& a, const FilterEstimate& b) {
  return a.t_ns == b.t_ns && a.initialised == b.initialised && a.q_OM.coeffs() == b.q_OM.coeffs() &&
         a.cov_theta_O == b.cov_theta_O && a.gyro_bias_I2 == b.gyro_bias_I2 && a.cov_gyro_bias == b.cov_gyro_bias &&
         a.p_OM_O == b.p_OM_O && a.p_OT_O == b.p_OT_O;
}

bool finite_estimate(const FilterEstimate& e) {
  return e.q_OM.coeffs().allFinite() && e.cov_theta_O.allFinite() && e.gyro_bias_I2.allFinite() &&
         e.cov_gyro_bias.allFinite() && e.p_OM_O.allFinite() && e.p_OT_O.allFinite();
}

// The counters a rejected or dropped sample may change; everything else must stay.
bool same_counters_but_rejections(const FilterDiagnostics& a, const FilterDiagnostics& b) {
  return a.predictions == b.predictions && a.ots_accepted == b.ots_accepted && a.ots_gated == b.ots_gated &&
         a.ots_occluded == b.ots_occluded && a.tilt_updates == b.tilt_updates && a.healthy == b.healthy;
}

// The index of the newest event before `i` (at least `back` events back) of the same kind
// (OTS, or IMU of the same IMU); events.size() if none.
std::size_t older_of_same_kind(const std::vector<Event>& events, std::size_t i, std::size_t back) {
  for (std::size_t j = i >= back ? i - back + 1 : 0; j-- > 0;) {
    const Event& a = events[j];
    const Event& b = events[i];
    if (a.is_imu == b.is_imu && (!a.is_imu || a.imu.imu == b.imu.imu)) return j;
  }
  return events.size();
}

// 3-dof orientation NEES of an estimate against the truth, in the filters' convention.
double nees_theta(const Quat& q_true, const FilterEstimate& est) {
  const Vec3 d = so3::log(q_true * est.q_OM.conjugate());
  return d.dot(est.cov_theta_O.llt().solve(d));
}

}  // namespace

// ---- Timestamp guards ------------------------------------------------------------------------

TEMPLATE_TEST_CASE("Filter conformance rejects duplicate and older samples and keeps its state",
                   "[filters][conformance]", OTSIMU_CONFORMING_FILTERS) {
  SyntheticOptions o;
  o.duration_s = 8.0;
  o.ots_latency_ns = 30'000'000;  // frames arrive after later IMU samples (eskf re-propagates)
  o.occlusions = {{5.0, 6.5}};
  const std::vector<Event> events = events_of(o);
  const auto clean = make<TestType>(o, calibration_for(o));
  const auto dirty = make<TestType>(o, calibration_for(o));
  std::int64_t duplicates = 0, older = 0;
  int traces_left = 0, counts_wrong = 0;
  for (std::size_t i = 0; i < events.size(); ++i) {
    feed(*clean, events[i]);
    feed(*dirty, events[i]);
    if (i < 50 || i % 23 != 0) continue;
    const FilterEstimate before = dirty->estimate();
    const FilterDiagnostics diag_before = dirty->diagnostics();
    feed(*dirty, events[i]);  // the same sample again: a duplicate
    ++duplicates;
    const std::size_t j = older_of_same_kind(events, i, 10);
    REQUIRE(j < events.size());
    feed(*dirty, events[j]);  // one from the past
    ++older;
    const FilterDiagnostics& d = dirty->diagnostics();
    if (!same_estimate(before, dirty->estimate())) ++traces_left;
    if (d.rejected_duplicate != diag_before.rejected_duplicate + 1 ||
        d.rejected_out_of_order != diag_before.rejected_out_of_order + 1 || !same_counters_but_rejections(diag_before, d))
      ++counts_wrong;
  }
  INFO(TestType::kName << ": " << duplicates << " duplicates and " << older << " older samples fed");
  REQUIRE(duplicates > 50);
  CHECK(traces_left == 0);   // the state right after a rejection is the state before it
  CHECK(counts_wrong == 0);  // each rejection counted once, as what it is, and nothing else
  CHECK(dirty->diagnostics().rejected_duplicate == duplicates);
  CHECK(dirty->diagnostics().rejected_out_of_order == older);
  CHECK(dirty->diagnostics().healthy);
  // Rejected samples leave no trace: the end state is bit for bit the clean run's.
  CHECK(same_estimate(dirty->estimate(), clean->estimate()));
  CHECK(clean->diagnostics().rejected_duplicate == 0);
}

TEMPLATE_TEST_CASE("Filter conformance survives a long gap between samples", "[filters][conformance]",
                   OTSIMU_CONFORMING_FILTERS) {
  // No filter defines a largest gap: a 60 s silence must leave a finite state whose covariance
  // has not shrunk.
  SyntheticOptions o;
  o.duration_s = 3.0;
  std::vector<Event> events = events_of(o);
  const auto f = make<TestType>(o, calibration_for(o));
  for (const Event& e : events) feed(*f, e);
  const FilterEstimate before = f->estimate();
  REQUIRE(before.initialised);
  const TimeNs gap_ns = 60 * kNsPerS;
  for (std::size_t i = events.size() - 30; i < events.size(); ++i) {
    Event e = events[i];
    (e.is_imu ? e.imu.t_ns : e.ots.t_ns) += gap_ns;
    e.ots.arrival_ns += gap_ns;
    if (!e.is_imu) e.ots.visible = false;  // the marker is still hidden after the gap
    feed(*f, e);
  }
  const FilterEstimate after = f->estimate();
  INFO(TestType::kName);
  CHECK(f->diagnostics().healthy);
  CHECK(finite_estimate(after));
  CHECK(after.t_ns > before.t_ns + gap_ns / 2);
  CHECK(after.cov_theta_O.trace() >= before.cov_theta_O.trace());
  CHECK(f->diagnostics().rejected_out_of_order == 0);
}

// ---- Non-finite input --------------------------------------------------------------------------

TEMPLATE_TEST_CASE("Filter conformance drops non-finite gyro accelerometer and OTS input",
                   "[filters][conformance]", OTSIMU_CONFORMING_FILTERS) {
  SyntheticOptions o;
  o.duration_s = 6.0;
  o.occlusions = {{4.0, 5.0}};
  const std::vector<Event> events = events_of(o);
  const auto clean = make<TestType>(o, calibration_for(o));
  const auto dirty = make<TestType>(o, calibration_for(o));
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  // Each bad sample is stamped 1 ns after a good one of its stream, so a filter that let it
  // through its guards would also change what follows.
  auto bad_imu = [&](const ImuSample& good, int k) {
    ImuSample s = good;
    s.t_ns += 1;
    switch (k % 4) {
      case 0: s.gyro_rad_s.x() = nan; break;
      case 1: s.accel_m_s2.y() = nan; break;
      case 2: s.gyro_rad_s.z() = inf; break;
      default: s.accel_m_s2.x() = -inf; break;
    }
    return s;
  };
  auto bad_ots = [&](const OtsSample& good, int k) {
    OtsSample s = good;
    s.t_ns += 1;
    s.arrival_ns += 1;
    s.visible = true;
    switch (k % 4) {
      case 0: s.q_OM.coeffs().x() = nan; break;
      case 1: s.p_OM_O.z() = inf; break;
      case 2: s.q_OM.coeffs().w() = -inf; break;
      default: s.q_OM.coeffs().setZero(); break;  // finite but no rotation
    }
    return s;
  };
  int injected = 0, imu_kinds = 0, ots_kinds = 0, traces_left = 0, not_counted = 0;
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    feed(*clean, e);
    feed(*dirty, e);
    if (i < 30 || i % 7 != 0) continue;  // 7: every position of the 11-event cycle (2 IMUs at 100 Hz, OTS at 20 Hz)
    const FilterEstimate before = dirty->estimate();
    const FilterDiagnostics diag_before = dirty->diagnostics();
    if (e.is_imu) {
      dirty->predict(bad_imu(e.imu, imu_kinds++));
    } else {
      dirty->update(bad_ots(e.ots, ots_kinds++));
    }
    ++injected;
    const FilterDiagnostics& d = dirty->diagnostics();
    if (!same_estimate(before, dirty->estimate())) ++traces_left;
    if (d.numerical_repairs != diag_before.numerical_repairs + 1 || !same_counters_but_rejections(diag_before, d))
      ++not_counted;
  }
  INFO(TestType::kName << ": " << injected << " non-finite or unusable samples fed");
  REQUIRE(imu_kinds > 100);
  REQUIRE(ots_kinds > 15);
  CHECK(traces_left == 0);
  CHECK(not_counted == 0);
  CHECK(dirty->diagnostics().healthy);  // dropped input is not numerical trouble of the filter
  CHECK(finite_estimate(dirty->estimate()));
  CHECK(same_estimate(dirty->estimate(), clean->estimate()));
}

// ---- No heap allocation per step -------------------------------------------------------------

TEMPLATE_TEST_CASE("Filter conformance allocates nothing per predict update or estimate",
                   "[filters][conformance][allocation]", OTSIMU_CONFORMING_FILTERS) {
  // Every code path of a run: latency (re-propagation, pending frames), occlusion with tilt
  // updates, an outlier (gate), duplicates and out-of-order samples, estimate() calls.
  SyntheticOptions o;
  o.duration_s = 30.0;
  o.ots_latency_ns = 30'000'000;
  o.occlusions = {{12.0, 18.0}};
  o.outliers = {{22.0, Vec3(0.1, 0.0, 0.0)}};
  const std::vector<Event> late = events_of(o);
  // Frames that arrive before the IMU of their instant (IMU late by 20 ms): the pending queue.
  SyntheticOptions early_o = o;
  early_o.ots_latency_ns = 0;
  early_o.imu1_first = false;
  std::vector<Event> early = events_of(early_o);
  for (std::size_t k = 2; k < early.size(); ++k) {  // each frame ahead of the two IMU samples of its instant
    if (!early[k].is_imu && early[k - 1].is_imu && early[k - 2].is_imu && early[k - 1].imu.t_ns == early[k].ots.t_ns)
      std::rotate(early.begin() + static_cast<std::ptrdiff_t>(k - 2), early.begin() + static_cast<std::ptrdiff_t>(k),
                  early.begin() + static_cast<std::ptrdiff_t>(k + 1));
  }
  for (const std::vector<Event>* events : {&late, static_cast<const std::vector<Event>*>(&early)}) {
    const auto f = make<TestType>(o, calibration_for(o));
    const std::size_t warmup = 1000;
    for (std::size_t i = 0; i < warmup; ++i) feed(*f, (*events)[i]);
    double sink = 0.0;
    AllocationCounter counter;
    for (std::size_t i = warmup; i < events->size(); ++i) {
      const Event& e = (*events)[i];
      feed(*f, e);
      if (i % 50 == 0) feed(*f, e);                  // duplicate
      if (i % 77 == 0) feed(*f, (*events)[i - 40]);  // out of order
      sink += f->estimate().q_OM.w();
    }
    const std::int64_t allocations = counter.stop();
    INFO(TestType::kName << (events == &early ? " (OTS ahead of the IMU)" : " (OTS 30 ms late)"));
    CHECK(allocations == 0);
    CHECK(std::isfinite(sink));
    const FilterDiagnostics& d = f->diagnostics();
    CHECK(d.ots_accepted > 400);
    CHECK(d.ots_occluded >= 100);
    if (std::string_view(TestType::kName) == "eskf") {  // its tilt and gate paths ran too
      CHECK(d.tilt_updates > 5);
      CHECK(d.ots_gated >= 1);
    }
  }
}

// ---- The error convention --------------------------------------------------------------------

TEMPLATE_TEST_CASE("Filter conformance reports errors as R_true = Exp(dtheta_O) R_est in the OTS frame",
                   "[filters][conformance][convention]", OTSIMU_CONFORMING_FILTERS) {
  // A still marker at a generic orientation (1.2 rad from the identity, so that an O-frame and a
  // marker-frame vector differ), seen exactly for 1 s, then hidden for 2 s (the covariance grows
  // by the gyro's and the bias's terms), then one frame Exp(delta) R_est: the truth moved by a
  // known small rotation on the left. A filter in the convention moves its estimate by
  // Log(R_new R_est^T) = K delta with K = P (P + R)^-1 from its own reported P (O frame) and the OTS
  // R; one that replaces the orientation by the frame moves it by delta.
  SyntheticOptions o;
  o.q_OM0 = Quat(Eigen::AngleAxisd(1.2, Vec3(1, -2, 0.5).normalized()));
  FusionCalibration cal = calibration_for(o);
  cal.gyro_bias_I2.setZero();  // the gyro reads exactly zero: no motion, no bias
  FilterConfig cfg = TestType::config(o);
  cfg.eskf.tilt.enabled = false;  // only the OTS moves the orientation
  // An anisotropic OTS covariance in O (sigmas 0.05, 0.15, 0.4 deg along rotated axes): reported in
  // another frame, cov_theta_O would differ from it.
  const Mat3 axes = so3::exp(Vec3(0.3, -0.6, 0.9));
  const Vec3 sig = Vec3(0.05, 0.15, 0.4) * kRadPerDeg;
  const Mat3 R = axes * sig.cwiseAbs2().asDiagonal() * axes.transpose();
  cfg.noise.ots_orientation_cov_rad2 = R;
  const auto f = make_filter(TestType::kName, cfg, cal);
  const Quat q0 = o.q_OM0;
  const Vec3 f_O = o.q_WO.conjugate() * Vec3(0, 0, kStandardGravity);
  auto step = [&](TimeNs t, bool frame, bool visible, const Quat& q_frame) {
    ImuSample s1{t, ImuId::I1, Vec3::Zero(), o.q_OI1.conjugate() * f_O};
    ImuSample s2{t, ImuId::I2, Vec3::Zero(), (q0 * o.q_MI2).conjugate() * f_O};
    f->predict(s1);
    f->predict(s2);
    if (!frame) return;
    OtsSample ots;
    ots.t_ns = ots.arrival_ns = t;
    ots.visible = visible;
    ots.spheres_seen = visible ? 4 : 0;
    ots.q_OM = q_frame;
    ots.p_OM_O = o.p_OM_O;
    f->update(ots);
  };
  const TimeNs dt = 10'000'000;
  step(0, true, true, q0);
  INFO(TestType::kName);
  REQUIRE(f->estimate().initialised);
  // The first frame's covariance is the OTS's own, in O.
  CHECK((f->estimate().cov_theta_O - R).norm() <= 1e-9 * R.norm());
  for (int k = 1; k < 300; ++k) step(k * dt, k % 5 == 0, k < 100, q0);
  const FilterEstimate before = f->estimate();
  REQUIRE(before.initialised);
  CHECK(so3::angle_between(before.q_OM, q0) < 1e-9);  // a still marker stays where it was seen
  const Vec3 delta = Vec3(0.8, -0.5, 0.6) * (0.1 * kRadPerDeg);
  step(300 * dt, true, true, so3::exp_quat(delta) * before.q_OM);
  const FilterEstimate after = f->estimate();
  const Mat3 P = before.cov_theta_O;
  const Mat3 K = TestType::kReplacesOrientation ? Mat3::Identity() : Mat3(P * (P + R).inverse());
  const Vec3 expected = K * delta;
  const Vec3 left = so3::log(after.q_OM * before.q_OM.conjugate());   // the convention: O frame, on the left
  const Vec3 right = so3::log(before.q_OM.conjugate() * after.q_OM);  // the marker-frame reading
  INFO("moved by " << left.transpose() << " (O frame), expected K delta = " << expected.transpose());
  CHECK(f->diagnostics().last_update_accepted);
  CHECK((left - expected).norm() <= 0.02 * expected.norm());
  CHECK(left.dot(delta) > 0.0);
  // The check can tell the conventions apart: in the marker frame the same move is elsewhere.
  CHECK((right - expected).norm() > 0.2 * expected.norm());
}

// ---- NEES on matched data --------------------------------------------------------------------

TEMPLATE_TEST_CASE("Filter conformance mean orientation NEES lies in its 95 percent band on matched data",
                   "[filters][conformance][consistency]", OTSIMU_CONFORMING_FILTERS) {
  // 30 seeds of a 10 deg / 5 s sine, visible for 10 s, then 4 s hidden. The sensors err as the
  // filter's model says, and the quantities it estimates are drawn from its own priors: the
  // start-up bias error, and (for the states it has) the gyro scale and mounting errors.
  constexpr int kSeeds = 30;
  SyntheticOptions o;
  o.duration_s = 14.0;
  o.occlusions = {{10.0, 15.0}};
  const FilterConfig cfg = TestType::config(o);
  struct Checkpoint {
    double t_s;
    const char* exempt;  // why not checked; nullptr: checked
    double sum = 0.0;
    int n = 0;
  };
  std::vector<Checkpoint> checkpoints = {{5.0, TestType::kNoNeesVisible},
                                         {9.95, TestType::kNoNeesVisible},
                                         {13.9, TestType::kNoNeesOccluded}};
  for (int seed = 0; seed < kSeeds; ++seed) {
    o.seed = static_cast<std::uint64_t>(seed + 1);
    Rng prior(5000 + static_cast<std::uint64_t>(seed));
    const Vec3 bias_error = cfg.initial_gyro_bias_sigma_rad_s * prior.normal3();
    SyntheticOptions run = o;
    if (cfg.eskf.estimate_gyro_scale || cfg.eskf.estimate_gyro_misalignment)
      run.gyro_scale_error_I2 = cfg.eskf.initial_gyro_scale_sigma * prior.normal3();
    FusionCalibration cal = calibration_for(run, bias_error);
    if (cfg.eskf.estimate_gyro_misalignment) {
      // The filter turns rates by R_MI2 Exp(m): a calibration R_MI2_true Exp(-m) leaves it m to find.
      const Vec3 m = cfg.eskf.initial_gyro_misalignment_sigma_rad * prior.normal3();
      cal.q_MI2 = (run.q_MI2 * so3::exp_quat(-m)).normalized();
    }
    const auto f = make_filter(TestType::kName, cfg, cal);
    generate(run, [&](const Event& e) {
      feed(*f, e);
      if (!e.is_imu || e.imu.imu != ImuId::I2) return;
      const double t = ns_to_s(e.imu.t_ns - run.t0_ns);
      for (Checkpoint& c : checkpoints) {
        if (std::abs(t - c.t_s) > 1e-6) continue;
        const FilterEstimate est = f->estimate();
        if (!est.initialised) continue;
        c.sum += nees_theta(e.q_OM_true, est);
        ++c.n;
      }
    });
  }
  for (const Checkpoint& c : checkpoints) {
    REQUIRE(c.n == kSeeds);
    const double mean = c.sum / c.n;
    const double lo = chi2_quantile(0.025, 3 * c.n) / c.n, hi = chi2_quantile(0.975, 3 * c.n) / c.n;
    if (c.exempt) {
      WARN(TestType::kName << " at t = " << c.t_s << " s: NEES " << mean << " not checked against [" << lo << ", "
                           << hi << "]: " << c.exempt);
      continue;
    }
    INFO(TestType::kName << " at t = " << c.t_s << " s: mean NEES " << mean << " over " << c.n << " runs, band [" << lo
                         << ", " << hi << "]");
    CHECK(mean > lo);
    CHECK(mean < hi);
  }
}
