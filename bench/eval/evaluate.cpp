#include "bench/eval/evaluate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "bench/eval/metrics.hpp"
#include "fusion/so3.hpp"

namespace otsimu::bench {

double nees3(const Vec3& err, const Mat3& cov) {
  const Eigen::LDLT<Mat3> ldlt(cov);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 0).all())
    return std::numeric_limits<double>::quiet_NaN();
  return err.dot(ldlt.solve(err));
}

FilterRunMetrics evaluate_filter(Filter& filter, const EvaluationInputs& in, FilterTrace* trace,
                                 const EstimateObserver& observer) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const sensors::SampleStream& stream = *in.stream;
  const EvaluationWindow& w = in.window;
  const double occ_len_s = ns_to_s(w.occlusion_end_ns - w.occlusion_start_ns);
  const TimeNs visible_rms_from_ns =
      std::max({w.tracking_start_ns, w.visible_from_ns, w.occlusion_start_ns - s_to_ns(w.visible_rms_s)});
  const TimeNs trace_step_ns = s_to_ns(in.trace_step_s);
  TimeNs next_trace_ns = w.tracking_start_ns + trace_step_ns;
  if (trace) *trace = FilterTrace{};
  double trace_nis_sum = 0;
  int trace_nis_n = 0;

  FilterRunMetrics fm;
  std::vector<double> win_t, win_e;
  double vis_sq = 0;
  int vis_n = 0;
  double nis_sum = 0;
  std::int64_t last_seen_updates = 0;
  bool have_start = false;
  FilterEstimate at_start;
  Quat ref_at_start = Quat::Identity();
  bool have_last = false;
  FilterEstimate last;
  Quat ref_last = Quat::Identity();

  for (const sensors::StreamEvent& ev : *in.events) {
    if (ev.kind == sensors::StreamEvent::Kind::imu) {
      const ImuSample& x = stream.imu[ev.index];
      if (x.t_ns <= w.tracking_start_ns) continue;
      filter.predict(x);
      if (x.imu != ImuId::I2) continue;
      const FilterEstimate est = filter.estimate();
      if (!est.initialised) continue;
      Quat q_ref;
      const bool have_ref = in.reference(x.t_ns, q_ref);
      if (observer) observer(x.t_ns, est, have_ref ? &q_ref : nullptr);
      const double e = have_ref ? so3::angle_between(q_ref, est.q_OM) : kNaN;
      if (have_ref) {
        if (x.t_ns < w.occlusion_start_ns) {
          if (x.t_ns >= visible_rms_from_ns) {
            vis_sq += e * e;
            ++vis_n;
          }
        } else if (x.t_ns <= w.occlusion_end_ns) {
          win_t.push_back(ns_to_s(x.t_ns - w.occlusion_start_ns));
          win_e.push_back(e * kDegPerRad);
          last = est;
          ref_last = q_ref;
          have_last = true;
        }
      }
      if (x.t_ns < w.occlusion_start_ns) {
        at_start = est;
        have_start = have_ref;
        if (have_ref) ref_at_start = q_ref;
      }
      if (trace && x.t_ns >= next_trace_ns) {
        // The first IMU2 sample at or after each grid point (on the grid itself for simulations).
        while (next_trace_ns <= x.t_ns) next_trace_ns += trace_step_ns;
        trace->t_s.push_back(ns_to_s(x.t_ns - w.tracking_start_ns));
        trace->error_deg.push_back(static_cast<float>(e * kDegPerRad));
        trace->sigma_deg.push_back(
            static_cast<float>(std::sqrt(std::max(0.0, est.cov_theta_O.trace())) * kDegPerRad));
        trace->nees_theta.push_back(
            have_ref ? static_cast<float>(nees3(so3::log(q_ref * est.q_OM.conjugate()), est.cov_theta_O))
                     : static_cast<float>(kNaN));
        trace->nis.push_back(trace_nis_n ? static_cast<float>(trace_nis_sum / trace_nis_n) : static_cast<float>(kNaN));
        trace->nis_count.push_back(trace_nis_n);
        trace_nis_sum = 0;
        trace_nis_n = 0;
      }
    } else {
      const OtsSample& o = stream.ots[ev.index];
      if (o.t_ns <= w.tracking_start_ns) continue;
      const std::int64_t accepted_before = filter.diagnostics().ots_accepted;
      filter.update(o);
      const FilterDiagnostics& d = filter.diagnostics();
      const std::int64_t seen = d.ots_accepted + d.ots_gated;
      if (seen > last_seen_updates && d.last_nis_dof > 0) {
        nis_sum += d.last_nis;
        fm.nis_dof = d.last_nis_dof;
        ++fm.nis_count;
        trace_nis_sum += d.last_nis;
        ++trace_nis_n;
      }
      last_seen_updates = seen;
      if (d.ots_accepted > accepted_before && o.t_ns >= w.occlusion_start_ns && o.t_ns < w.occlusion_end_ns)
        ++fm.ots_used_in_window;
    }
  }
  if (trace) trace->nis_dof = fm.nis_dof;

  // Section 6 of the design brief: the divergence rate is the least-squares slope of e(t) over
  // the window; the end rate e(T)/T is the paper's reading of its tables.
  fm.diagnostics = filter.diagnostics();
  fm.divergence_rate_deg_s = metrics::least_squares_slope(win_t, win_e);
  fm.end_error_deg = win_e.empty() ? kNaN : win_e.back();
  fm.end_rate_deg_s = occ_len_s > 0 ? fm.end_error_deg / occ_len_s : kNaN;
  fm.tip_error_mm =
      have_last ? metrics::tip_error_m(ref_last, last.q_OM, in.tip_dir_M, in.instrument_length_m) * 1e3 : kNaN;
  fm.rms_visible_deg = vis_n ? std::sqrt(vis_sq / vis_n) * kDegPerRad : kNaN;
  fm.nis_mean = fm.nis_count ? nis_sum / static_cast<double>(fm.nis_count) : kNaN;
  if (have_start) {
    // Bias covariance in O: the gyro bias lives in I2, R_OI2 = R_OM R_MI2.
    const Mat3 R_OI2 = (at_start.q_OM * in.q_MI2).toRotationMatrix();
    fm.predicted_rate_deg_s =
        std::sqrt(std::max(0.0, (R_OI2 * at_start.cov_gyro_bias * R_OI2.transpose()).trace())) * kDegPerRad;
    fm.nees_theta_start = nees3(so3::log(ref_at_start * at_start.q_OM.conjugate()), at_start.cov_theta_O);
    fm.nees_bias_start = in.true_gyro_bias_at_occlusion
                             ? nees3(*in.true_gyro_bias_at_occlusion - at_start.gyro_bias_I2, at_start.cov_gyro_bias)
                             : kNaN;
  }
  if (have_last) fm.nees_theta_end = nees3(so3::log(ref_last * last.q_OM.conjugate()), last.cov_theta_O);
  return fm;
}

}  // namespace otsimu::bench
