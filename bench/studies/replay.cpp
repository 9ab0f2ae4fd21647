#include "bench/studies/replay.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "bench/eval/evaluate.hpp"
#include "bench/io/hdf5_recording.hpp"
#include "bench/eval/runner.hpp"
#include "bench/scenario/yaml_strict.hpp"
#include "fusion/calibration/static_detection.hpp"
#include "fusion/filters/filters.hpp"
#include "fusion/so3.hpp"

namespace otsimu::bench {
namespace {

// otsimu's own files (sim/sensors/stream.hpp) as column mappings, so that they go through the
// same bad-row checks as any other recording. Reading is exact: those files print every double
// in its shortest round-trip form.
constexpr const char* kOtsimuImuSpec =
    "time=t_ns:ns,gyro=gyro_x,gyro_y,gyro_z:rad/s,accel=accel_x,accel_y,accel_z:m/s2,select=sensor:";
constexpr const char* kOtsimuOtsSpec =
    "time=t_ns:ns,arrival=arrival_ns:ns,visible=visible,spheres=spheres_seen,quat=qw,qx,qy,qz:wxyz,pos=px,py,pz:m";

TimeNs median_spacing(const std::vector<TimeNs>& t) {
  if (t.size() < 2) return 0;
  std::vector<TimeNs> d;
  d.reserve(t.size() - 1);
  for (std::size_t i = 1; i < t.size(); ++i) d.push_back(t[i] - t[i - 1]);
  auto mid = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), mid, d.end());
  return *mid;
}

OrientationSeries series_of(const std::vector<OtsSample>& frames) {
  OrientationSeries s;
  for (const OtsSample& o : frames) {
    if (!o.visible) continue;
    s.t_ns.push_back(o.t_ns);
    s.q_OM.push_back(o.q_OM);
  }
  return s;
}

recording::OtsRecording read_poses(const std::filesystem::path& file, PoseFileFormat format,
                                   const std::optional<recording::ColumnMapping>& columns,
                                   const recording::ReadOptions& options) {
  switch (format) {
    case PoseFileFormat::kOtsimu:
      return recording::read_ots_csv(file, recording::ColumnMapping::parse(kOtsimuOtsSpec), options);
    case PoseFileFormat::kCsv:
      if (!columns) throw std::invalid_argument(file.string() + ": a generic CSV needs its column mapping");
      return recording::read_ots_csv(file, *columns, options);
    case PoseFileFormat::kPoses:
      return recording::read_pose_lines(file, options);
  }
  throw std::logic_error("read_poses: unknown format");
}

Json report_json(const recording::ReadReport& r) {
  Json j = Json::object();
  j["file"] = r.source;
  j["lines"] = r.lines;
  j["data_rows"] = r.data_rows;
  j["accepted_rows"] = r.accepted_rows;
  j["skipped_rows"] = r.skipped_rows();
  Json issues = Json::object();
  for (std::size_t k = 0; k < recording::kRowIssueCount; ++k) {
    const auto kind = static_cast<recording::RowIssue>(k);
    Json i = Json::object();
    i["count"] = r.issue(kind).count;
    i["first_lines"] = Json(r.issue(kind).first_lines);
    issues[std::string(recording::to_string(kind))] = i;
  }
  j["skipped"] = issues;
  j["rotations_normalised"] = r.rotations_normalised.count;
  j["max_rotation_defect"] = r.max_rotation_defect;
  j["median_spacing_ms"] = static_cast<double>(r.median_spacing_ns) * 1e-6;
  j["max_spacing_ms"] = static_cast<double>(r.max_spacing_ns) * 1e-6;
  return j;
}

Json vec_json(const Vec3& v) { return Json(std::vector<double>{v.x(), v.y(), v.z()}); }

// A recording the filters can run on: at least 2 visible OTS frames, at least 1 s of IMU, the
// OTS frames overlapping the IMU's time by at least 1 s, and no IMU gap longer than 1 s (the
// filters cannot propagate across it). Anything less gives only NaN figures: an error.
void check_coverage(const sensors::SampleStream& st, const std::string& imu_source, const std::string& ots_source) {
  constexpr TimeNs kSecond = 1'000'000'000;
  const auto secs = [](TimeNs t) { return std::to_string(static_cast<double>(t) * 1e-9); };
  std::vector<TimeNs> ots;
  for (const OtsSample& o : st.ots)
    if (o.visible) ots.push_back(o.t_ns);
  if (ots.size() < 2)
    throw std::invalid_argument(ots_source + ": only " + std::to_string(ots.size()) +
                                " visible OTS frame(s): the filters need a tracked stream");
  std::sort(ots.begin(), ots.end());
  std::vector<TimeNs> imu;
  for (const ImuSample& m : st.imu)
    if (m.imu == ImuId::I2) imu.push_back(m.t_ns);
  if (imu.size() < 2) throw std::invalid_argument(imu_source + ": fewer than 2 IMU samples");
  const TimeNs i0 = imu.front(), i1 = imu.back();
  if (i1 - i0 < kSecond)
    throw std::invalid_argument(imu_source + ": the IMU covers only " + secs(i1 - i0) + " s; at least 1 s is needed");
  for (std::size_t k = 1; k < imu.size(); ++k)
    if (imu[k] - imu[k - 1] > kSecond)
      throw std::invalid_argument(imu_source + ": a gap of " + secs(imu[k] - imu[k - 1]) + " s in the IMU after t = " +
                                  secs(imu[k - 1]) + " s (limit 1 s): the filters cannot bridge it");
  const TimeNs lo = std::max(i0, ots.front()), hi = std::min(i1, ots.back());
  if (hi - lo < kSecond)
    throw std::invalid_argument(ots_source + ": the OTS frames (t = " + secs(ots.front()) + " to " + secs(ots.back()) +
                                " s) overlap the IMU's (t = " + secs(i0) + " to " + secs(i1) + " s) by " +
                                (hi > lo ? secs(hi - lo) : std::string("0")) +
                                " s; at least 1 s is needed (same clock and time unit?)");
}

}  // namespace

bool OrientationSeries::at(TimeNs t, Quat& q) const {
  const auto it = std::lower_bound(t_ns.begin(), t_ns.end(), t);
  if (it == t_ns.end()) return false;
  const auto k = static_cast<std::size_t>(it - t_ns.begin());
  if (t_ns[k] == t) {
    q = q_OM[k];
    return true;
  }
  if (k == 0) return false;
  const TimeNs gap = t_ns[k] - t_ns[k - 1];
  if (max_gap_ns > 0 && gap > max_gap_ns) return false;
  // Slerp at the fraction of the way from sample k-1 to sample k (shortest arc).
  const double alpha = static_cast<double>(t - t_ns[k - 1]) / static_cast<double>(gap);
  q = q_OM[k - 1].slerp(alpha, q_OM[k]);
  return true;
}

Recording read_recording(const RecordingFiles& f) {
  Recording rec;
  if (!f.hdf5.empty()) {
    recording::Hdf5Recording h =
        recording::read_hdf5_recording(f.hdf5, recording::Hdf5Layout::parse(f.hdf5_layout), f.read);
    if (h.imu.empty()) throw std::invalid_argument(f.hdf5.string() + ": no IMU sample");
    rec.stream.imu = std::move(h.imu);
    rec.stream.ots = std::move(h.ots);
    // The movement column as spans of consecutive 1s.
    for (std::size_t i = 0; i < h.movement.size();) {
      if (!h.movement[i]) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j + 1 < h.movement.size() && h.movement[j + 1]) ++j;
      rec.movement.emplace_back(h.movement_t_ns[i], h.movement_t_ns[j]);
      i = j + 1;
    }
    rec.reports.push_back(std::move(h.imu_report));
    rec.reports.push_back(std::move(h.ots_report));
    check_coverage(rec.stream, f.hdf5.string(), f.hdf5.string());
    rec.t0_ns = std::min(rec.stream.imu.front().t_ns, rec.stream.ots.front().t_ns);
    return rec;
  }
  std::vector<ImuSample> imu1, imu2;
  if (!f.imu_columns) {
    // Both IMUs from otsimu's imu.csv, each read through its own `sensor` selection.
    for (const ImuId id : {ImuId::I1, ImuId::I2}) {
      const std::string sensor = id == ImuId::I1 ? "I1" : "I2";
      const auto mapping = recording::ColumnMapping::parse(std::string(kOtsimuImuSpec) + sensor);
      try {
        recording::ImuRecording r = recording::read_imu_csv(f.imu, mapping, id, f.read);
        r.report.source += " [" + sensor + "]";
        (id == ImuId::I1 ? imu1 : imu2) = std::move(r.samples);
        rec.reports.push_back(std::move(r.report));
      } catch (const recording::RecordingError& e) {
        // A file without IMU1 rows is fine (the tilt correction then has nothing to use).
        if (id == ImuId::I1 && e.report().data_rows == 0) continue;
        throw;
      }
    }
  } else {
    recording::ImuRecording r2 = recording::read_imu_csv(f.imu, *f.imu_columns, ImuId::I2, f.read);
    imu2 = std::move(r2.samples);
    rec.reports.push_back(std::move(r2.report));
    if (!f.imu1.empty()) {
      recording::ImuRecording r1 = recording::read_imu_csv(f.imu1, *f.imu_columns, ImuId::I1, f.read);
      imu1 = std::move(r1.samples);
      rec.reports.push_back(std::move(r1.report));
    }
  }
  if (imu2.empty()) throw std::invalid_argument(f.imu.string() + ": no IMU2 sample");
  rec.stream.imu = sensors::merge_imu(imu1, imu2);

  recording::OtsRecording ots = read_poses(f.ots, f.ots_format, f.ots_columns, f.read);
  rec.stream.ots = std::move(ots.samples);
  rec.reports.push_back(std::move(ots.report));
  if (std::none_of(rec.stream.ots.begin(), rec.stream.ots.end(), [](const OtsSample& o) { return o.visible; }))
    throw std::invalid_argument(f.ots.string() + ": no visible OTS frame");

  if (!f.truth.empty()) {
    rec.truth_source = f.truth.string();
    if (f.ots_format == PoseFileFormat::kOtsimu) {
      const std::vector<TruthSample> truth = sensors::read_truth_csv(f.truth);
      OrientationSeries s;
      for (const TruthSample& t : truth) {
        s.t_ns.push_back(t.t_ns);
        s.q_OM.push_back(t.q_OM);
      }
      rec.truth = std::move(s);
    } else {
      recording::OtsRecording t =
          read_poses(f.truth, f.ots_format, f.truth_columns ? f.truth_columns : f.ots_columns, f.read);
      rec.truth = series_of(t.samples);
      rec.reports.push_back(std::move(t.report));
    }
  }
  // Stamps in the wrong unit read as a rate far from any IMU's or tracker's.
  const auto unit_name = [](recording::TimeUnit u) {
    return u == recording::TimeUnit::s ? "s" : u == recording::TimeUnit::ms ? "ms" : u == recording::TimeUnit::us ? "us" : "ns";
  };
  const std::string imu_unit = f.imu_columns ? unit_name(f.imu_columns->time_unit) : "ns";
  const std::string ots_unit = f.ots_format == PoseFileFormat::kCsv && f.ots_columns ? unit_name(f.ots_columns->time_unit) : "ns";
  for (const recording::ReadReport& r : rec.reports)
    check_time_rate(r.median_spacing_ns, r.source, r.source.find(f.ots.filename().string()) != std::string::npos ? ots_unit : imu_unit);
  check_coverage(rec.stream, f.imu.string(), f.ots.string());
  rec.t0_ns = std::min(rec.stream.imu.front().t_ns, rec.stream.ots.front().t_ns);
  return rec;
}

std::optional<Mat3> ots_orientation_cov_at_rest(const sensors::SampleStream& stream, TimeNs from_ns, TimeNs to_ns) {
  std::vector<Quat> q;
  for (const OtsSample& o : stream.ots)
    if (o.visible && o.t_ns >= from_ns && o.t_ns < to_ns) q.push_back(o.q_OM);
  if (q.size() < 10) return std::nullopt;
  // Rotation vectors about the first frame (small angles at rest), then their sample covariance.
  std::vector<Vec3> d;
  Vec3 mean = Vec3::Zero();
  for (const Quat& x : q) {
    d.push_back(so3::log(x * q.front().conjugate()));
    mean += d.back();
  }
  mean /= static_cast<double>(d.size());
  Mat3 cov = Mat3::Zero();
  for (const Vec3& x : d) cov += (x - mean) * (x - mean).transpose();
  return Mat3(cov / static_cast<double>(d.size() - 1));
}

namespace {

using Windows = std::vector<std::pair<TimeNs, TimeNs>>;

// The occlusion windows as absolute times, checked against the rest and the recording.
Windows checked_windows(const ReplaySettings& set, TimeNs t0, TimeNs t_end) {
  Windows windows;
  for (const auto& [a, b] : set.occlude_s) {
    const std::string w = std::to_string(a) + ":" + std::to_string(b);
    if (!(b > a)) throw std::invalid_argument("replay: window " + w + ": END must be after START");
    if (a < set.rest_s)
      throw std::invalid_argument("replay: window " + w + " starts before the end of the start-up rest (" +
                                  std::to_string(set.rest_s) + " s): the filters start there");
    if (t0 + s_to_ns(b) > t_end)
      throw std::invalid_argument("replay: window " + w + " ends after the recording (" +
                                  std::to_string(ns_to_s(t_end - t0)) + " s from its start)");
    if (!windows.empty() && t0 + s_to_ns(a) < windows.back().second)
      throw std::invalid_argument("replay: window " + w + " starts before the previous one ends: give the windows "
                                  "in time order, without overlap");
    windows.emplace_back(t0 + s_to_ns(a), t0 + s_to_ns(b));
  }
  return windows;
}

// What the filters are given and what they are scored against.
struct ReplayStreams {
  sensors::SampleStream stream;  // thinned, with the windows' frames withheld
  OrientationSeries reference;
};

ReplayStreams replay_streams(const Recording& rec, const ReplaySettings& set, const Windows& windows,
                             ReplayResult& out) {
  ReplayStreams io;
  // Thinning to a tracker's rate: the filters get the kept frames only.
  io.stream = rec.stream;
  std::vector<OtsSample> reference_frames = rec.stream.ots;
  TimeNs full_rate_spacing = 0;
  if (set.ots_rate_hz) {
    std::vector<TimeNs> all_t;
    for (const OtsSample& o : rec.stream.ots)
      if (o.visible) all_t.push_back(o.t_ns);
    full_rate_spacing = median_spacing(all_t);
    ThinnedOts thin = thin_ots(rec.stream.ots, *set.ots_rate_hz);
    out.ots_thinned_out = thin.reference.size();
    io.stream.ots = std::move(thin.kept);
    reference_frames = std::move(thin.reference);
  }
  // Withhold the frames inside the windows; the reference keeps them.
  for (OtsSample& o : io.stream.ots) {
    if (o.visible) ++out.ots_visible_recorded;
    for (const auto& [a, b] : windows)
      if (o.visible && o.t_ns >= a && o.t_ns < b) {
        o.visible = false;
        ++out.ots_withheld;
      }
  }
  if (rec.truth) {
    io.reference = *rec.truth;
    out.reference = "truth";
  } else if (set.ots_rate_hz) {
    io.reference = series_of(reference_frames);
    // One full-rate frame in every thinned period is missing from it: allow that gap.
    io.reference.max_gap_ns = static_cast<TimeNs>((set.max_gap_periods + 1.0) * static_cast<double>(full_rate_spacing));
    out.reference = "full-rate OTS frames the filters were not given";
  } else {
    io.reference = series_of(rec.stream.ots);
    io.reference.max_gap_ns =
        static_cast<TimeNs>(set.max_gap_periods * static_cast<double>(median_spacing(io.reference.t_ns)));
    out.reference = "withheld OTS frames";
  }
  return io;
}

// Fault injection, the motion calibration and the gyro bias of the start-up rest: the calibration
// the filters are given.
FusionCalibration replay_calibration(const ReplaySettings& set, sensors::SampleStream& stream, ReplayResult& out) {
  FusionCalibration cal = set.calibration;
  out.ots_cov_theta_O = set.ots_cov_theta_O;
  out.ots_sigma_per_rad_s = set.ots_sigma_per_rad_s;
  if (set.faults.any()) out.faults_hidden = inject_dropouts(stream, set.faults);
  if (set.motion_calibration) {
    MotionCalibrationSettings ms = set.motion;
    ms.gyro_noise_density = set.sensors.imu2.gyroscope_noise_density;
    out.motion = calibrate_from_motion(stream, cal.q_MI2, out.tracking_start_ns, ms, "the recording");
    if (out.motion->ots_sigma_rad > 0) {
      out.ots_cov_theta_O = Mat3::Identity() * out.motion->ots_sigma_rad * out.motion->ots_sigma_rad;
      out.ots_sigma_per_rad_s = out.motion->ots_sigma_per_rad_s;
    }
  }
  if (set.faults.any()) inject_gyro_faults(stream, set.faults);

  // The start-up rest: the IMU2 gyro bias, as the bench measures it.
  std::vector<Vec3> rest_rates;
  for (const ImuSample& x : stream.imu)
    if (x.imu == ImuId::I2 && x.t_ns <= out.tracking_start_ns) rest_rates.push_back(x.gyro_rad_s);
  if (rest_rates.size() >= 2) cal.gyro_bias_I2 = calib::gyro_bias_at_rest(rest_rates).bias;
  return cal;
}

// A scenario-shaped description of the replay, for derive_filter_config and the reports.
Scenario replay_description(const ReplaySettings& set, const sensors::SampleStream& stream) {
  Scenario desc = set.sensors;
  if (desc.name.empty()) desc.name = "replay";
  desc.label = "replay";
  desc.experiment = Experiment::kTracking;
  desc.rest_s = set.rest_s;
  desc.occlusion.accumulate_s = set.occlude_s.front().first - set.rest_s;
  desc.occlusion.window_s = set.occlude_s.front().second - set.occlude_s.front().first;
  desc.instrument_length_mm = set.instrument_length_m * 1e3;
  desc.paper.reset();
  std::vector<TimeNs> ots_t;
  for (const OtsSample& o : stream.ots) ots_t.push_back(o.t_ns);
  if (const TimeNs dt = median_spacing(ots_t); dt > 0) desc.ots.rate_hz = 1e9 / static_cast<double>(dt);
  return desc;
}

// Raw OTS error while visible before window k, against an independent truth only (against itself
// it is 0); NaN when there is none.
double raw_visible_rms_deg(const Recording& rec, const ReplaySettings& set, const ReplayStreams& io,
                           TimeNs tracking_start_ns, TimeNs visible_from_ns, TimeNs window_start_ns) {
  double sq = 0;
  int n = 0;
  if (rec.truth) {
    for (const OtsSample& o : io.stream.ots) {
      Quat q;
      if (!o.visible || o.t_ns < tracking_start_ns || o.t_ns >= window_start_ns || !io.reference.at(o.t_ns, q))
        continue;
      sq += std::pow(so3::angle_between(q, o.q_OM), 2);
      ++n;
    }
  } else if (set.ots_rate_hz) {
    // Against the full-rate frames the filters were not given, at the instants the filters are
    // scored (IMU2 samples over the same visible seconds): the thinned frames slerped between
    // neighbours, the best the tracker alone offers there (and non-causal, unlike a filter).
    OrientationSeries given = series_of(io.stream.ots);
    given.max_gap_ns = static_cast<TimeNs>(1.5e9 / *set.ots_rate_hz);
    for (const ImuSample& x : io.stream.imu) {
      Quat q, g;
      if (x.imu != ImuId::I2 || x.t_ns < visible_from_ns || x.t_ns >= window_start_ns ||
          !io.reference.at(x.t_ns, q) || !given.at(x.t_ns, g))
        continue;
      sq += std::pow(so3::angle_between(q, g), 2);
      ++n;
    }
  }
  return n > 0 ? std::sqrt(sq / n) * kDegPerRad : std::numeric_limits<double>::quiet_NaN();
}

// The filter's configuration on a real rig.
FilterConfig replay_filter_config(const Scenario& desc, const FilterSpec& spec, const VariantSetup& setup,
                                  const ReplayResult& out) {
  FilterSpec real = spec;
  if (out.motion) {
    // A real rig after the motion calibration: robust OTS updates for its outlier frames, and
    // no online scale states where the gyro map was estimated and applied (its residual is
    // the fit's uncertainty, 0.03-0.3 %, carried by the rate-proportional gyro noise).
    if (!real.robust_probability) real.robust_probability = 0.99;
    if (!real.estimate_gyro_scale && out.motion->map_applied) real.estimate_gyro_scale = false;
  }
  FilterConfig config = derive_filter_config(desc, real, setup);
  config.noise.ots_orientation_sigma_per_rad_s = out.ots_sigma_per_rad_s;
  if (out.motion) {
    config.noise.gyroscope_noise_density = std::max(config.noise.gyroscope_noise_density, out.motion->gyro_density);
    config.noise.gyroscope_noise_per_rad_s = out.motion->gyro_per_rad_s;
  }
  return config;
}

}  // namespace

ReplayResult replay(const Recording& rec, const ReplaySettings& set) {
  const auto wall0 = std::chrono::steady_clock::now();
  if (set.occlude_s.empty()) throw std::invalid_argument("replay: at least one occlusion window is needed");
  if (set.sensors.filters.empty()) throw std::invalid_argument("replay: no filter given");
  ReplayResult out;
  const TimeNs t0 = rec.t0_ns;
  const TimeNs t_end = std::max(rec.stream.imu.back().t_ns, rec.stream.ots.back().t_ns);
  out.tracking_start_ns = t0 + s_to_ns(set.rest_s);
  const Windows windows = checked_windows(set, t0, t_end);
  ReplayStreams io = replay_streams(rec, set, windows, out);
  const FusionCalibration cal = replay_calibration(set, io.stream, out);
  const Scenario desc = replay_description(set, io.stream);
  VariantSetup setup;
  setup.tracking_start_ns = out.tracking_start_ns;
  setup.ots_cov_theta_O = out.ots_cov_theta_O;

  const std::vector<sensors::StreamEvent> events = sensors::arrival_order(io.stream);
  TrackingVariantResult& v = out.variant;
  v.mc.runs.resize(windows.size());
  v.mc.traces.resize(windows.size());
  for (std::size_t k = 0; k < windows.size(); ++k) {
    RunMetrics& rm = v.mc.runs[k];
    rm.run = k;
    const TimeNs visible_from = std::max(k > 0 ? windows[k - 1].second : out.tracking_start_ns,
                                         windows[k].first - s_to_ns(EvaluationWindow{}.visible_rms_s));
    rm.rms_visible_raw_deg = raw_visible_rms_deg(rec, set, io, out.tracking_start_ns, visible_from, windows[k].first);
    std::size_t ref_points = 0;
    bool count_points = true;  // for the first filter only
    EvaluationInputs in;
    in.stream = &io.stream;
    in.events = &events;
    in.window = {out.tracking_start_ns, windows[k].first, windows[k].second};
    // The visible phase of window k starts where window k-1 ended (the filter ran blind before).
    in.window.visible_from_ns = k > 0 ? windows[k - 1].second : out.tracking_start_ns;
    in.reference = [&reference = io.reference, &ref_points, &count_points, &windows, k](TimeNs t, Quat& q) {
      const bool ok = reference.at(t, q);
      if (ok && count_points && t >= windows[k].first && t <= windows[k].second) ++ref_points;
      return ok;
    };
    in.tip_dir_M = set.tip_dir_M;
    in.instrument_length_m = set.instrument_length_m;
    in.q_MI2 = cal.q_MI2;
    RunTraces& traces = v.mc.traces[k];
    FilterTrace ft;
    for (const FilterSpec& spec : desc.filters) {
      std::unique_ptr<Filter> filter = make_filter(spec.name, replay_filter_config(desc, spec, setup, out), cal);
      // Traces of the first window's run only: the filters' runs are the same for every window.
      rm.filters.push_back(evaluate_filter(*filter, in, k == 0 ? &ft : nullptr));
      count_points = false;
      if (k == 0) traces.add(std::move(ft));
    }
    out.reference_points.push_back(ref_points);
  }
  v.scenario = desc;
  for (const auto& [a, b] : set.occlude_s) v.occlusions_s.emplace_back(a - set.rest_s, b - set.rest_s);
  out.windows_s = set.occlude_s;
  out.calibration = cal;
  v.floor_deg_s = bias_floor_deg_s(desc, setup, desc.occlusion.accumulate_s);
  v.ots_cov_theta_O = out.ots_cov_theta_O;
  v.mc.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

Json replay_inputs_json(const Recording& rec, const ReplayResult& r, const ReplayCalibration& cal) {
  Json j = Json::object();
  Json inputs = Json::array();
  for (const recording::ReadReport& rep : rec.reports) inputs.push_back(report_json(rep));
  j["inputs"] = inputs;
  if (!rec.truth_source.empty()) j["truth"] = rec.truth_source;
  j["time_origin_ns"] = rec.t0_ns;
  j["tracking_start_s"] = ns_to_s(r.tracking_start_ns - rec.t0_ns);
  Json w = Json::array();
  for (const auto& [a, b] : r.windows_s) w.push_back(Json(std::vector<double>{a, b}));
  j["windows_s"] = w;
  j["reference"] = r.reference;
  j["reference_points_in_window"] = Json(r.reference_points);
  j["ots_visible_recorded"] = r.ots_visible_recorded;
  j["ots_withheld"] = r.ots_withheld;
  Json c = Json::object();
  c["source"] = cal.source;
  const Json keys = replay_calibration_keys(r.calibration);  // kept alive: items() refers into it
  for (const auto& [key, value] : keys.items()) c[key] = value;
  c["gyro_bias_I2_at_rest_deg_s"] = vec_json(r.calibration.gyro_bias_I2 * kDegPerRad);
  Json d = Json::array();
  for (const std::string& k : cal.defaulted) d.push_back(k);
  c["defaulted"] = d;
  j["calibration"] = c;
  return j;
}

}  // namespace otsimu::bench
