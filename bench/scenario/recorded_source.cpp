#include "bench/scenario/recorded_source.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>

#include "bench/studies/replay.hpp"
#include "sim/sensors/stream.hpp"

namespace otsimu::bench {
namespace {

std::string first_line(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(path.string() + ": cannot be opened");
  std::string line;
  std::getline(in, line);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return line;
}

}  // namespace

RecordedPoses read_recorded_poses(const MotionSpec& motion, const std::filesystem::path& path) {
  RecordedPoses out;
  sim::PoseSeries& s = out.series;
  if (!motion.hdf5.empty()) {
    RecordingFiles files;
    files.hdf5 = path;
    files.hdf5_layout = motion.hdf5_layout;
    const Recording rec = read_recording(files);
    out.t0_ns = rec.t0_ns;
    for (const OtsSample& o : rec.stream.ots) {
      if (!o.visible) continue;
      s.t_ns.push_back(o.t_ns);
      s.q_OM.push_back(o.q_OM);
      s.p_OM_O.push_back(o.p_OM_O);
    }
    return out;
  }
  const std::string header = first_line(path);
  if (header.rfind(sensors::kTruthCsvHeader.substr(0, 8), 0) == 0) {  // "t_ns,qw,": truth.csv
    for (const TruthSample& t : sensors::read_truth_csv(path)) {
      s.t_ns.push_back(t.t_ns);
      s.q_OM.push_back(t.q_OM);
      s.p_OM_O.push_back(t.p_OM_O);
    }
  } else if (header.rfind(sensors::kOtsCsvHeader, 0) == 0) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (const OtsSample& o : sensors::read_ots_csv(path).samples) {
      s.t_ns.push_back(o.t_ns);
      s.q_OM.push_back(o.visible ? o.q_OM : Quat(nan, nan, nan, nan));
      s.p_OM_O.push_back(o.visible ? o.p_OM_O : Vec3::Constant(nan));
    }
  } else {
    throw std::invalid_argument(path.string() + ": not an otsimu truth.csv or ots.csv (header '" + header.substr(0, 60) +
                                "')");
  }
  if (!s.t_ns.empty()) out.t0_ns = s.t_ns.front();
  return out;
}

void load_recorded_motion(MotionSpec& motion, const std::filesystem::path& path) {
  const RecordedPoses rec = read_recorded_poses(motion, path);
  const TimeNs from = rec.t0_ns + s_to_ns(motion.from_s.value_or(0.0));
  const TimeNs to = motion.to_s ? rec.t0_ns + s_to_ns(*motion.to_s) : std::numeric_limits<TimeNs>::max();
  sim::PoseSeries kept;
  for (std::size_t i = 0; i < rec.series.t_ns.size(); ++i) {
    const TimeNs t = rec.series.t_ns[i];
    if (t < from || t > to) continue;
    kept.t_ns.push_back(t);
    kept.q_OM.push_back(rec.series.q_OM[i]);
    kept.p_OM_O.push_back(rec.series.p_OM_O[i]);
  }
  sim::RecordedMotionOptions o;
  o.knot_s = motion.knot_s;
  try {
    motion.recorded = std::make_shared<const sim::RecordedMotion>(kept, o);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path.string() + ": " + std::to_string(kept.t_ns.size()) + " frame(s) in the replayed part: " +
                                e.what());
  }
  motion.recorded_origin_ns = from;
  motion.recorded_span_s = ns_to_s(motion.recorded->end_ns() - from);
  motion.recorded_path = path;
  if (motion.recorded_span_s < 1.0)
    throw std::invalid_argument(path.string() + ": the replayed motion spans " + std::to_string(motion.recorded_span_s) +
                                " s; at least 1 s is needed");
  if (motion.recorded_span_s > kMaxRunS)
    throw std::invalid_argument(path.string() + ": the replayed motion spans " + std::to_string(motion.recorded_span_s) +
                                " s, longer than the " + std::to_string(static_cast<int>(kMaxRunS)) +
                                " s limit (from_s / to_s cut it)");
}

}  // namespace otsimu::bench
