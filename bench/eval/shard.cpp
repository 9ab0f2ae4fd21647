#include "bench/eval/shard.hpp"

#include "bench/io/output_dir.hpp"

#include <charconv>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace otsimu::bench {
namespace {

constexpr std::string_view kMagic = "OTSIMU-PART 1\n";

std::uint64_t fnv1a(std::string_view data, std::uint64_t h = 1469598103934665603ull) {
  for (const unsigned char c : data) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string hex(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

class Writer {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  template <class T>
  void put_vec(const std::vector<T>& v) {
    put(static_cast<std::uint64_t>(v.size()));
    if (!v.empty()) out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  std::string& str() { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(std::string_view data, std::string file) : data_(data), file_(std::move(file)) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    need(sizeof(T));
    T v;
    std::memcpy(&v, data_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }
  template <class T>
  std::vector<T> get_vec() {
    const auto n = get<std::uint64_t>();
    if (n > (data_.size() - pos_) / sizeof(T)) fail();
    std::vector<T> v(static_cast<std::size_t>(n));
    if (n) std::memcpy(v.data(), data_.data() + pos_, v.size() * sizeof(T));
    pos_ += v.size() * sizeof(T);
    return v;
  }
  bool done() const { return pos_ == data_.size(); }
  [[noreturn]] void fail() const {
    throw std::invalid_argument(file_ + ": truncated or damaged part file");
  }

 private:
  void need(std::size_t n) const {
    if (data_.size() - pos_ < n) fail();
  }
  std::string_view data_;
  std::string file_;
  std::size_t pos_ = 0;
};

static_assert(std::is_trivially_copyable_v<FilterRunMetrics>);

void put_run(Writer& w, const RunMetrics& r) {
  w.put(static_cast<std::uint64_t>(r.run));
  w.put_vec(r.filters);
  w.put(r.rms_visible_raw_deg);
  w.put(r.ots_noise_about_stage_axis_deg);
  w.put(r.gyro_bias_truth_change_deg_s);
  // The calibration figures the reports use (summary.json's calibration block, runs.csv).
  const CalibrationOutcome& c = r.calibration;
  w.put(static_cast<std::uint8_t>(c.estimated));
  w.put(c.q_MI2_error_deg);
  w.put(c.q_OI1_error_deg);
  w.put(c.gravity_dir_error_deg);
  for (int i = 0; i < 3; ++i) w.put(c.accel_bias_error_I1[i]);
  for (int i = 0; i < 3; ++i) w.put(c.accel_bias_error_I2[i]);
  w.put(static_cast<std::int32_t>(c.poses_seen));
}

RunMetrics get_run(Reader& rd) {
  RunMetrics r;
  r.run = rd.get<std::uint64_t>();
  r.filters = rd.get_vec<FilterRunMetrics>();
  r.rms_visible_raw_deg = rd.get<double>();
  r.ots_noise_about_stage_axis_deg = rd.get<double>();
  r.gyro_bias_truth_change_deg_s = rd.get<double>();
  CalibrationOutcome& c = r.calibration;
  c.estimated = rd.get<std::uint8_t>() != 0;
  c.q_MI2_error_deg = rd.get<double>();
  c.q_OI1_error_deg = rd.get<double>();
  c.gravity_dir_error_deg = rd.get<double>();
  for (int i = 0; i < 3; ++i) c.accel_bias_error_I1[i] = rd.get<double>();
  for (int i = 0; i < 3; ++i) c.accel_bias_error_I2[i] = rd.get<double>();
  c.poses_seen = rd.get<std::int32_t>();
  return r;
}

void put_traces(Writer& w, const RunTraces& t) {
  w.put_vec(t.t_s);
  w.put(static_cast<std::uint64_t>(t.error_deg.size()));
  for (std::size_t f = 0; f < t.error_deg.size(); ++f) {
    w.put_vec(t.error_deg[f]);
    w.put_vec(t.sigma_deg[f]);
    w.put_vec(t.nees_theta[f]);
    w.put_vec(t.nis[f]);
    w.put_vec(t.nis_count[f]);
  }
  w.put_vec(t.nis_dof);
}

RunTraces get_traces(Reader& rd) {
  RunTraces t;
  t.t_s = rd.get_vec<double>();
  const auto nf = rd.get<std::uint64_t>();
  if (nf > 1000) rd.fail();
  for (std::uint64_t f = 0; f < nf; ++f) {
    t.error_deg.push_back(rd.get_vec<float>());
    t.sigma_deg.push_back(rd.get_vec<float>());
    t.nees_theta.push_back(rd.get_vec<float>());
    t.nis.push_back(rd.get_vec<float>());
    t.nis_count.push_back(rd.get_vec<int>());
  }
  t.nis_dof = rd.get_vec<int>();
  return t;
}

}  // namespace

ShardSpec parse_shard(std::string_view text) {
  const auto bad = [&] {
    return std::invalid_argument("--shard expects I/N with 0 <= I < N (e.g. 0/4 .. 3/4), got '" + std::string(text) + "'");
  };
  const std::size_t slash = text.find('/');
  if (slash == std::string_view::npos) throw bad();
  ShardSpec s;
  const char* a = text.data();
  const auto r1 = std::from_chars(a, a + slash, s.index);
  const auto r2 = std::from_chars(a + slash + 1, a + text.size(), s.count);
  if (r1.ec != std::errc() || r1.ptr != a + slash || r2.ec != std::errc() || r2.ptr != a + text.size() || s.count < 1 ||
      s.index < 0 || s.index >= s.count)
    throw bad();
  return s;
}

double run_cost(const Scenario& s) {
  double c = s.settle_s + s.duration_s();
  if (s.calibration.source == CalibrationSpec::Source::kEstimated)
    c += s.calibration.poses * (s.calibration.settle_s + s.calibration.record_s);
  return c;
}

std::vector<RunRange> shard_ranges(const std::vector<const Scenario*>& variants, const std::vector<int>& runs,
                                   ShardSpec shard) {
  double total = 0;
  for (std::size_t v = 0; v < variants.size(); ++v) total += run_cost(*variants[v]) * runs[v];
  std::vector<RunRange> out(variants.size());
  // Pair p of cost w, starting at cumulative cost C, goes to shard floor((C + w/2) / total * N):
  // monotone in p, so every shard's pairs are contiguous, and each variant's runs in a shard too.
  double cum = 0;
  for (std::size_t v = 0; v < variants.size(); ++v) {
    const double w = run_cost(*variants[v]);
    bool open = false;
    for (int r = 0; r < runs[v]; ++r) {
      const double mid = (cum + 0.5 * w) / total * shard.count;
      int owner = static_cast<int>(mid);
      if (owner >= shard.count) owner = shard.count - 1;
      if (owner == shard.index) {
        if (!open) out[v].first = r;
        out[v].end = r + 1;
        open = true;
      }
      cum += w;
    }
  }
  return out;
}

std::string program_identity() {
  std::string id = "otsimu " OTSIMU_VERSION_STRING;
  std::ifstream exe("/proc/self/exe", std::ios::binary);
  if (exe) {
    std::uint64_t h = 1469598103934665603ull;
    std::vector<char> buf(1 << 20);
    while (exe) {
      exe.read(buf.data(), static_cast<std::streamsize>(buf.size()));
      h = fnv1a(std::string_view(buf.data(), static_cast<std::size_t>(exe.gcount())), h);
    }
    id += " (executable " + hex(h) + ")";
  }
  return id;
}

std::string job_fingerprint(const std::vector<const Scenario*>& variants, const std::vector<int>& runs) {
  std::uint64_t h = fnv1a("otsimu-job");
  for (std::size_t v = 0; v < variants.size(); ++v) {
    const Scenario& s = *variants[v];
    h = fnv1a(s.name + "\n" + s.label + "\n" + std::to_string(s.seed) + "\n" + std::to_string(runs[v]) + "\n" +
                  json_compact(s.effective) + "\n" + json_compact(s.swept) + "\n",
              h);
  }
  return hex(h);
}

void write_part(const std::filesystem::path& file, Json header, const std::vector<PartVariant>& variants) {
  Json vj = Json::array();
  Writer w;
  for (const PartVariant& pv : variants) {
    const TrackingVariantResult& r = pv.result;
    Json j = Json::object();
    j["variant"] = pv.variant;
    j["first_run"] = r.mc.runs.empty() ? std::uint64_t{0} : r.mc.runs.front().run;
    j["runs"] = r.mc.runs.size();
    j["floor_deg_s"] = r.floor_deg_s;
    j["physics_s"] = r.physics_s;
    j["wall_s"] = r.mc.wall_s;
    std::vector<double> cov(r.ots_cov_theta_O.data(), r.ots_cov_theta_O.data() + 9);
    j["ots_cov_theta_O"] = Json(cov);
    j["stage_axis_O"] = Json(std::vector<double>{r.stage_axis_O[0], r.stage_axis_O[1], r.stage_axis_O[2]});
    vj.push_back(j);
    w.put(static_cast<std::uint64_t>(pv.variant));
    w.put(static_cast<std::uint64_t>(r.mc.runs.size()));
    for (std::size_t k = 0; k < r.mc.runs.size(); ++k) {
      put_run(w, r.mc.runs[k]);
      put_traces(w, k < r.mc.traces.size() ? r.mc.traces[k] : RunTraces{});
    }
  }
  header["variants"] = vj;
  const std::string text = json_compact(header);
  std::string out(kMagic);
  out += std::to_string(text.size()) + "\n" + text;
  out += w.str();
  write_text_file(file, out);
}

Part read_part(const std::filesystem::path& path) {
  std::filesystem::path file = path;
  if (std::filesystem::is_directory(file)) file /= kPartFileName;
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::invalid_argument(file.string() + ": cannot open (not a part of `--shard`?)");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string data = ss.str();
  if (data.compare(0, kMagic.size(), kMagic) != 0)
    throw std::invalid_argument(file.string() + ": not an otsimu part file (written by `--shard I/N`)");
  const std::size_t nl = data.find('\n', kMagic.size());
  if (nl == std::string::npos) throw std::invalid_argument(file.string() + ": truncated part file");
  std::size_t len = 0;
  const auto res = std::from_chars(data.data() + kMagic.size(), data.data() + nl, len);
  if (res.ec != std::errc() || nl + 1 + len > data.size()) throw std::invalid_argument(file.string() + ": truncated part file");
  Part p;
  p.path = file;
  p.header = parse_json(std::string_view(data).substr(nl + 1, len), file.string());
  Reader rd(std::string_view(data).substr(nl + 1 + len), file.string());
  try {
    const Json& vj = p.header.at("variants");
    if (!vj.is_array()) throw std::invalid_argument(file.string() + ": bad part header: \"variants\" is not an array");
    for (const Json& j : vj) {
      PartVariant pv;
      pv.variant = static_cast<std::size_t>(rd.get<std::uint64_t>());
      if (pv.variant != j.at("variant").get<std::uint64_t>()) rd.fail();
      const auto n = rd.get<std::uint64_t>();
      TrackingVariantResult& r = pv.result;
      for (std::uint64_t k = 0; k < n; ++k) {
        r.mc.runs.push_back(get_run(rd));
        r.mc.traces.push_back(get_traces(rd));
      }
      r.floor_deg_s = j.at("floor_deg_s").get<double>();
      r.physics_s = j.at("physics_s").get<double>();
      r.mc.wall_s = j.at("wall_s").get<double>();
      const Json& cov = j.at("ots_cov_theta_O");
      for (int i = 0; i < 9; ++i) r.ots_cov_theta_O.data()[i] = cov.at(static_cast<std::size_t>(i)).get<double>();
      const Json& ax = j.at("stage_axis_O");
      for (int i = 0; i < 3; ++i) r.stage_axis_O[i] = ax.at(static_cast<std::size_t>(i)).get<double>();
      p.variants.push_back(std::move(pv));
    }
  } catch (const Json::exception& e) {
    // A header that parses but lacks a key or has one of another type.
    throw std::invalid_argument(file.string() + ": bad part header: " + json_error_text(e));
  }
  if (!rd.done()) rd.fail();
  return p;
}

}  // namespace otsimu::bench
