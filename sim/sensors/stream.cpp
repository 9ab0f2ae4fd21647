#include "sim/sensors/stream.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <limits>
#include <memory>
#include <system_error>
#include <type_traits>

namespace otsimu::sensors {

// ---- stream -----------------------------------------------------------------------------------

std::vector<ImuSample> merge_imu(std::span<const ImuSample> a, std::span<const ImuSample> b) {
  std::vector<ImuSample> out;
  out.reserve(a.size() + b.size());
  const auto before = [](const ImuSample& x, const ImuSample& y) {
    if (x.t_ns != y.t_ns) return x.t_ns < y.t_ns;
    return static_cast<int>(x.imu) < static_cast<int>(y.imu);
  };
  std::merge(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out), before);
  return out;
}

std::vector<StreamEvent> arrival_order(const SampleStream& stream) {
  std::vector<StreamEvent> ev;
  ev.reserve(stream.imu.size() + stream.ots.size());
  for (std::size_t i = 0; i < stream.imu.size(); ++i) ev.push_back({stream.imu[i].t_ns, StreamEvent::Kind::imu, i});
  const auto n_imu = static_cast<std::ptrdiff_t>(ev.size());
  for (std::size_t i = 0; i < stream.ots.size(); ++i)
    ev.push_back({stream.ots[i].arrival_ns, StreamEvent::Kind::ots, i});
  const auto before = [](const StreamEvent& x, const StreamEvent& y) {
    if (x.arrival_ns != y.arrival_ns) return x.arrival_ns < y.arrival_ns;
    return x.kind == StreamEvent::Kind::imu && y.kind == StreamEvent::Kind::ots;
  };
  // A stable sort of the two runs. Each run is nearly always in order already (the simulator
  // writes them so; an OTS arrival jitter can reorder frames), and then one stable merge gives
  // the same order in linear time (a merge puts the IMU run first among equals, as `before` does).
  const auto mid = ev.begin() + n_imu;
  if (std::is_sorted(ev.begin(), mid, before) && std::is_sorted(mid, ev.end(), before)) {
    std::inplace_merge(ev.begin(), mid, ev.end(), before);
  } else {
    std::stable_sort(ev.begin(), ev.end(), before);
  }
  return ev;
}

namespace {

// One session of the rig's sensors over either kind of truth (a dense trajectory or static poses).
template <class Truth>
SensorRun simulate_session(const Truth& truth, const SensorSuiteParams& params, std::uint64_t root_seed,
                           std::uint64_t run_index, std::string_view session, const SensorInputs* inputs = nullptr) {
  SensorRun run;
  ImuModel imu1(params.imu1, ImuId::I1, Rng::for_stream(root_seed, run_index, "imu1"));
  ImuModel imu2(params.imu2, ImuId::I2, Rng::for_stream(root_seed, run_index, "imu2"));
  Rng ots_rng = Rng::for_stream(root_seed, run_index, "ots");
  if (!session.empty()) {
    imu1.set_noise_session(session);
    imu2.set_noise_session(session);
    ots_rng = ots_rng.child(session);
  }
  OtsModel ots(params.ots, ots_rng);
  constexpr bool kStatic = std::is_same_v<Truth, StaticTruth>;
  std::vector<ImuSample> s1, s2;
  if constexpr (kStatic) {
    s1 = imu1.simulate_static(truth, &run.imu1_bias);
    s2 = imu2.simulate_static(truth, &run.imu2_bias);
  } else if (inputs != nullptr) {
    s1 = imu1.simulate(inputs->imu1, &run.imu1_bias);
    s2 = imu2.simulate(inputs->imu2, &run.imu2_bias);
  } else {
    s1 = imu1.simulate(truth, &run.imu1_bias);
    s2 = imu2.simulate(truth, &run.imu2_bias);
  }
  // Each IMU's clock offset against the OTS (ImuParams::clock_offset_s): its stamps run late.
  for (auto [samples, p] : {std::pair{&s1, &params.imu1}, std::pair{&s2, &params.imu2}})
    if (p->clock_offset_s != 0.0)
      for (ImuSample& x : *samples) x.t_ns += s_to_ns(p->clock_offset_s);
  run.stream.imu = merge_imu(s1, s2);
  if constexpr (kStatic) {
    run.stream.ots = ots.simulate_static(truth, &run.stream.ots_reason);
  } else {
    run.stream.ots = ots.simulate(truth, &run.stream.ots_reason);
  }
  run.imu1_turn_on = imu1.turn_on();
  run.imu2_turn_on = imu2.turn_on();
  return run;
}

}  // namespace

SensorRun simulate_sensors_session(const TruthTrajectory& truth, const SensorSuiteParams& params,
                                   std::uint64_t root_seed, std::uint64_t run_index, std::string_view session) {
  return simulate_session(truth, params, root_seed, run_index, session);
}

SensorRun simulate_sensors_session(const StaticTruth& truth, const SensorSuiteParams& params,
                                   std::uint64_t root_seed, std::uint64_t run_index, std::string_view session) {
  return simulate_session(truth, params, root_seed, run_index, session);
}

SensorInputs sensor_inputs(const TruthTrajectory& truth, const SensorSuiteParams& params) {
  // The models' turn-on draws do not matter here: inputs() reads only the rate and averaging.
  SensorInputs in;
  in.imu1 = ImuModel(params.imu1, ImuId::I1, Rng()).inputs(truth);
  in.imu2 = ImuModel(params.imu2, ImuId::I2, Rng()).inputs(truth);
  return in;
}

SensorRun simulate_sensors(const TruthTrajectory& truth, const SensorSuiteParams& params, std::uint64_t root_seed,
                           std::uint64_t run_index, const SensorInputs* inputs) {
  return simulate_session(truth, params, root_seed, run_index, "", inputs);
}

// ---- CSV reading ------------------------------------------------------------------------------

CsvError::CsvError(std::string file, std::size_t line, std::size_t column, const std::string& message)
    : std::runtime_error(file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + message),
      file_(std::move(file)),
      line_(line),
      column_(column) {}

namespace {

// A regular file (not /dev/zero, a FIFO or a directory) of at most 1 GiB, the cap of every
// recording input (README, "Limits and guarantees").
std::string read_file(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  constexpr std::uintmax_t kMaxBytes = std::uintmax_t{1} << 30;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec) throw CsvError(path.string(), 0, 0, "cannot open: " + ec.message());
  if (st.type() == fs::file_type::directory) throw CsvError(path.string(), 0, 0, "cannot open: is a directory");
  if (st.type() != fs::file_type::regular) throw CsvError(path.string(), 0, 0, "cannot open: not a regular file");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (!ec && size > kMaxBytes) throw CsvError(path.string(), 0, 0, "larger than the 1024 MiB limit");
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) throw CsvError(path.string(), 0, 0, std::string("cannot open: ") + std::strerror(errno));
  std::string text;
  std::array<char, 1 << 16> chunk{};
  std::size_t n;
  while ((n = std::fread(chunk.data(), 1, chunk.size(), f)) > 0 && text.size() <= kMaxBytes) {
    text.append(chunk.data(), n);
  }
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) throw CsvError(path.string(), 0, 0, "read error");
  if (text.size() > kMaxBytes) throw CsvError(path.string(), 0, 0, "larger than the 1024 MiB limit");
  return text;
}

std::string quoted(std::string_view s) {
  constexpr std::size_t kMax = 40;
  std::string q = "'";
  q.append(s.substr(0, kMax));
  if (s.size() > kMax) q += "...";
  q += "'";
  return q;
}

// Walks a CSV text line by line and the current line field by field, keeping track of where it is.
class CsvCursor {
 public:
  CsvCursor(std::string_view text, std::string_view source) : text_(text), source_(source) {}

  // Next non-final line; false at the end (a final empty line is not a row).
  bool next_line() {
    if (pos_ >= text_.size()) return false;
    std::size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) end = text_.size();
    line_ = text_.substr(pos_, end - pos_);
    if (!line_.empty() && line_.back() == '\r') line_.remove_suffix(1);
    pos_ = end + 1;
    ++line_no_;
    field_start_ = 0;
    field_no_ = 0;
    return true;
  }

  std::string_view line() const { return line_; }
  std::size_t line_no() const { return line_no_; }

  [[noreturn]] void fail(std::size_t column, const std::string& message) const {
    throw CsvError(std::string(source_), line_no_, column, message);
  }

  // The next field of the current line; `name` is used in errors.
  std::string_view field(std::string_view name, bool last) {
    if (field_start_ > line_.size()) {
      fail(line_.size() + 1, "missing field '" + std::string(name) + "' (only " + std::to_string(field_no_) +
                                 " fields on this line)");
    }
    std::size_t end = line_.find(',', field_start_);
    if (end == std::string_view::npos) end = line_.size();
    if (last && end != line_.size()) {
      fail(end + 1, "too many fields: expected " + std::to_string(field_no_ + 1) + ", found more after '" +
                        std::string(name) + "'");
    }
    current_col_ = field_start_ + 1;
    const std::string_view f = line_.substr(field_start_, end - field_start_);
    field_start_ = end + 1;
    ++field_no_;
    return f;
  }

  double number(std::string_view name, bool last = false) {
    const std::string_view f = field(name, last);
    double x = 0.0;
    const auto r = std::from_chars(f.data(), f.data() + f.size(), x);
    if (f.empty() || r.ec != std::errc() || r.ptr != f.data() + f.size()) {
      fail(current_col_, "field '" + std::string(name) + "': expected a number, got " + quoted(f));
    }
    if (!std::isfinite(x)) fail(current_col_, "field '" + std::string(name) + "': not finite: " + quoted(f));
    return x;
  }

  std::int64_t integer(std::string_view name, std::int64_t lo, std::int64_t hi, bool last = false) {
    const std::string_view f = field(name, last);
    std::int64_t x = 0;
    const auto r = std::from_chars(f.data(), f.data() + f.size(), x);
    if (f.empty() || r.ec != std::errc() || r.ptr != f.data() + f.size()) {
      fail(current_col_, "field '" + std::string(name) + "': expected an integer, got " + quoted(f));
    }
    if (x < lo || x > hi) {
      fail(current_col_, "field '" + std::string(name) + "': " + std::to_string(x) + " is outside [" +
                             std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return x;
  }

  Vec3 vec(std::string_view name_x, std::string_view name_y, std::string_view name_z, bool last = false) {
    const double x = number(name_x);
    const double y = number(name_y);
    const double z = number(name_z, last);
    return Vec3(x, y, z);
  }

  // A quaternion written w, x, y, z; must be unit to 1e-6 and is kept exactly as written (our
  // own files carry full precision, so the check only rejects nonsense).
  Quat quat(std::string_view name_w, std::string_view name_x, std::string_view name_y, std::string_view name_z,
            bool last = false) {
    const std::size_t col = field_start_ + 1;
    const double w = number(name_w);
    const double x = number(name_x);
    const double y = number(name_y);
    const double z = number(name_z, last);
    const Quat q(w, x, y, z);
    if (std::abs(q.norm() - 1.0) > 1e-6) {
      fail(col, "quaternion (" + std::string(name_w) + ".." + std::string(name_z) + ") is not unit: norm " +
                    std::to_string(q.norm()));
    }
    return q;
  }

  std::size_t current_column() const { return current_col_; }
  std::string_view source() const { return source_; }

 private:
  std::string_view text_;
  std::string_view source_;
  std::size_t pos_ = 0;
  std::string_view line_;
  std::size_t line_no_ = 0;
  std::size_t field_start_ = 0;
  std::size_t field_no_ = 0;
  std::size_t current_col_ = 1;
};

constexpr std::int64_t kI64Min = std::numeric_limits<std::int64_t>::min();
constexpr std::int64_t kI64Max = std::numeric_limits<std::int64_t>::max();

// Reads the header; returns false when it is `base` and true when it is `base` + `extra`.
bool expect_header(CsvCursor& c, std::string_view base, std::string_view extra = {}) {
  if (!c.next_line()) {
    throw CsvError(std::string(c.source()), 1, 1, "empty file: expected the header '" + std::string(base) + "'");
  }
  const std::string_view h = c.line();
  if (h == base) return false;
  if (!extra.empty() && h.size() == base.size() + extra.size() && h.substr(0, base.size()) == base &&
      h.substr(base.size()) == extra) {
    return true;
  }
  // Point at the first differing character.
  std::size_t i = 0;
  while (i < h.size() && i < base.size() && h[i] == base[i]) ++i;
  std::string expected(base);
  if (!extra.empty()) expected.append("[").append(extra).append("]");  // (appended: g++ 12 warns on a + chain here)
  c.fail(i + 1, "unexpected header " + quoted(h) + "; expected '" + expected + "'");
}

void check_order(CsvCursor& c, TimeNs t, TimeNs prev, bool have_prev, bool strict) {
  if (!have_prev) return;
  if (t < prev || (strict && t == prev)) {
    c.fail(1, "t_ns " + std::to_string(t) + (strict ? " is not after" : " is before") + " the previous row's " +
                  std::to_string(prev));
  }
}

}  // namespace

std::vector<ImuSample> parse_imu_csv(std::string_view text, std::string_view source) {
  CsvCursor c(text, source);
  expect_header(c, kImuCsvHeader);
  std::vector<ImuSample> out;
  out.reserve(text.size() / 130 + 1);
  TimeNs prev = 0;
  while (c.next_line()) {
    if (c.line().empty()) c.fail(1, "empty line");
    ImuSample s;
    s.t_ns = c.integer("t_ns", kI64Min, kI64Max);
    check_order(c, s.t_ns, prev, !out.empty(), false);
    const std::string_view id = c.field("sensor", false);
    if (id == "I1") {
      s.imu = ImuId::I1;
    } else if (id == "I2") {
      s.imu = ImuId::I2;
    } else {
      c.fail(c.current_column(), "field 'sensor': expected I1 or I2, got " + quoted(id));
    }
    s.gyro_rad_s = c.vec("gyro_x", "gyro_y", "gyro_z");
    s.accel_m_s2 = c.vec("accel_x", "accel_y", "accel_z", true);
    prev = s.t_ns;
    out.push_back(s);
  }
  return out;
}

OtsCsv parse_ots_csv(std::string_view text, std::string_view source) {
  CsvCursor c(text, source);
  const bool with_reason = expect_header(c, kOtsCsvHeader, ",reason");
  OtsCsv out;
  out.samples.reserve(text.size() / 150 + 1);
  TimeNs prev = 0;
  while (c.next_line()) {
    if (c.line().empty()) c.fail(1, "empty line");
    OtsSample s;
    s.t_ns = c.integer("t_ns", kI64Min, kI64Max);
    check_order(c, s.t_ns, prev, !out.samples.empty(), true);
    s.arrival_ns = c.integer("arrival_ns", kI64Min, kI64Max);
    s.visible = c.integer("visible", 0, 1) == 1;
    s.spheres_seen = static_cast<std::uint8_t>(c.integer("spheres_seen", 0, 255));
    s.q_OM = c.quat("qw", "qx", "qy", "qz");
    s.p_OM_O = c.vec("px", "py", "pz", !with_reason);
    if (with_reason) {
      const std::string_view r = c.field("reason", true);
      OtsHidden reason;
      if (!parse_ots_hidden(r, reason)) {
        c.fail(c.current_column(), "field 'reason': unknown reason " + quoted(r) +
                                       " (visible, scheduled, dropout, out_of_volume, line_of_sight, joined by '|')");
      }
      if ((reason == OtsHidden::visible) != s.visible) {
        c.fail(c.current_column(), "field 'reason': " + quoted(r) + " contradicts visible = " +
                                       std::to_string(s.visible ? 1 : 0));
      }
      out.reasons.push_back(reason);
    }
    prev = s.t_ns;
    out.samples.push_back(s);
  }
  return out;
}

std::vector<TruthSample> parse_truth_csv(std::string_view text, std::string_view source) {
  CsvCursor c(text, source);
  expect_header(c, kTruthCsvHeader);
  std::vector<TruthSample> out;
  out.reserve(text.size() / 500 + 1);
  TimeNs prev = 0;
  while (c.next_line()) {
    if (c.line().empty()) c.fail(1, "empty line");
    TruthSample s;
    s.t_ns = c.integer("t_ns", kI64Min, kI64Max);
    check_order(c, s.t_ns, prev, !out.empty(), true);
    s.q_OM = c.quat("qw", "qx", "qy", "qz");
    s.p_OM_O = c.vec("px", "py", "pz");
    s.p_OT_O = c.vec("tip_x", "tip_y", "tip_z");
    s.stage_angle_rad = c.number("stage_angle_rad");
    s.sphere_visible_mask = static_cast<std::uint8_t>(c.integer("sphere_mask", 0, 15));
    s.q_OI1 = c.quat("q_OI1_w", "q_OI1_x", "q_OI1_y", "q_OI1_z");
    s.q_OI2 = c.quat("q_OI2_w", "q_OI2_x", "q_OI2_y", "q_OI2_z");
    s.omega_I1_I1 = c.vec("omega_I1_x", "omega_I1_y", "omega_I1_z");
    s.omega_I2_I2 = c.vec("omega_I2_x", "omega_I2_y", "omega_I2_z");
    s.f_I1_I1 = c.vec("f_I1_x", "f_I1_y", "f_I1_z");
    s.f_I2_I2 = c.vec("f_I2_x", "f_I2_y", "f_I2_z", true);
    prev = s.t_ns;
    out.push_back(s);
  }
  return out;
}

std::vector<ImuSample> read_imu_csv(const std::filesystem::path& path) {
  return parse_imu_csv(read_file(path), path.string());
}
OtsCsv read_ots_csv(const std::filesystem::path& path) { return parse_ots_csv(read_file(path), path.string()); }
std::vector<TruthSample> read_truth_csv(const std::filesystem::path& path) {
  return parse_truth_csv(read_file(path), path.string());
}

TruthTrajectory read_truth_trajectory(const std::filesystem::path& path, const RigGeometry& rig) {
  TruthTrajectory traj;
  traj.rig = rig;
  traj.samples = read_truth_csv(path);
  const auto& S = traj.samples;
  if (S.size() >= 2) traj.dt_ns = S[1].t_ns - S[0].t_ns;
  for (std::size_t k = 0; k < S.size(); ++k) {
    const TimeNs expect = static_cast<TimeNs>(k) * traj.dt_ns;
    if (S[k].t_ns != expect) {
      // Row k is on line k + 2 (after the header).
      throw CsvError(path.string(), k + 2, 1,
                     "truth rows must be evenly spaced from t = 0: t_ns " + std::to_string(S[k].t_ns) + ", expected " +
                         std::to_string(expect));
    }
  }
  return traj;
}

}  // namespace otsimu::sensors
