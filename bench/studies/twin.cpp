#include "bench/studies/twin.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "bench/eval/metrics.hpp"
#include "fusion/so3.hpp"

namespace otsimu::bench {
namespace {

// The filters' quantiles over the draws (NaN draws left out) and the ratios of each fusion filter
// to the gyro-only one.
void compare(const std::vector<std::string>& names, const std::vector<double>& real,
             const std::vector<std::vector<double>>& draws, TwinVariantResult& out) {
  for (std::size_t f = 0; f < names.size(); ++f) {
    TwinFilterComparison c;
    c.filter = names[f];
    c.real_deg = real[f];
    std::vector<double> finite;
    for (const auto& d : draws) {
      c.twin_deg.push_back(d.empty() ? std::nan("") : d[f]);
      if (std::isfinite(c.twin_deg.back())) finite.push_back(c.twin_deg.back());
    }
    c.twin_low_deg = metrics::percentile(finite, 100.0 * kTwinBandLow);
    c.twin_median_deg = metrics::percentile(finite, 50.0);
    c.twin_high_deg = metrics::percentile(finite, 100.0 * kTwinBandHigh);
    out.filters.push_back(std::move(c));
  }
  const auto gyro = std::find(names.begin(), names.end(), "gyro");
  if (gyro == names.end()) return;
  const auto g = static_cast<std::size_t>(gyro - names.begin());
  for (std::size_t f = 0; f < names.size(); ++f) {
    if (f == g) continue;
    TwinRatio r;
    r.numerator = names[f];
    r.denominator = "gyro";
    r.real = real[f] / real[g];
    std::vector<double> finite;
    for (const auto& d : draws) {
      r.twin.push_back(d.empty() ? std::nan("") : d[f] / d[g]);
      if (std::isfinite(r.twin.back())) finite.push_back(r.twin.back());
    }
    r.twin_median = metrics::percentile(finite, 50.0);
    out.ratios.push_back(std::move(r));
  }
}

}  // namespace

std::vector<double> mean_end_errors(const ReplayResult& replay) {
  const std::size_t nf = replay.variant.scenario.filters.size();
  std::vector<double> sum(nf, 0.0);
  std::vector<int> n(nf, 0);
  for (const RunMetrics& run : replay.variant.mc.runs)
    for (std::size_t f = 0; f < nf && f < run.filters.size(); ++f)
      if (std::isfinite(run.filters[f].end_error_deg)) {
        sum[f] += run.filters[f].end_error_deg;
        ++n[f];
      }
  for (std::size_t f = 0; f < nf; ++f) sum[f] = n[f] > 0 ? sum[f] / n[f] : std::nan("");
  return sum;
}

TwinVariantResult run_twin(const Scenario& s, const Recording& real_recording, const ReplaySettings& settings,
                           const ReplayResult& real, const TwinOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  TwinVariantResult out;
  out.label = s.label;
  PrepareOptions prepare;
  prepare.with_calibration = s.calibration.source == CalibrationSpec::Source::kEstimated;
  const VariantSetup setup = prepare_variant(s, nullptr, prepare);
  out.physics_s = setup.physics_s;

  // The twin's times are from its recorded motion's t = 0, the real recording's first sample.
  ReplaySettings twin = settings;
  twin.faults.at_ns -= real_recording.t0_ns;
  if (s.calibration.mounting_error_deg.squaredNorm() > 0)  // as the bench tells its filters (runner.cpp)
    twin.calibration.q_MI2 =
        (so3::exp_quat(-s.calibration.mounting_error_deg * kRadPerDeg) * twin.calibration.q_MI2).normalized();
  const bool rig_has_imu1 = std::any_of(real_recording.stream.imu.begin(), real_recording.stream.imu.end(),
                                        [](const ImuSample& x) { return x.imu == ImuId::I1; });

  const int runs = o.runs > 0 ? o.runs : s.runs;
  std::vector<std::vector<double>> draws(static_cast<std::size_t>(runs));
  const bool finished = parallel_runs(
      runs, std::max(1, o.threads),
      [&](int k) {
        PreparedRun pr = prepare_run(s, setup, static_cast<std::uint64_t>(k));
        Recording rec;
        rec.stream = std::move(pr.sensors.stream);
        if (!rig_has_imu1)
          std::erase_if(rec.stream.imu, [](const ImuSample& x) { return x.imu == ImuId::I1; });
        rec.t0_ns = 0;
        draws[static_cast<std::size_t>(k)] = mean_end_errors(replay(rec, twin));
      },
      o.progress, o.stop);
  out.interrupted = !finished;
  out.draws = runs;

  std::vector<std::string> names;
  for (const FilterSpec& f : settings.sensors.filters) names.push_back(f.name);
  compare(names, mean_end_errors(real), draws, out);
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace otsimu::bench
