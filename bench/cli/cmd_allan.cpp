// otsimu allan: noise characterisation of an IMU recording by the overlapping Allan deviation, and
// a Kalibr imu.yaml that a scenario (`imu2: {kalibr: imu.yaml}`) or `otsimu replay --imu-params`
// can use.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "bench/cli/cli_common.hpp"
#include "bench/io/json.hpp"
#include "bench/io/output_dir.hpp"
#include "bench/report/plot.hpp"
#include "bench/io/recording_io.hpp"
#include "fusion/characterisation/allan.hpp"

namespace otsimu::cli {
namespace {

namespace ch = characterisation;

// sigma_min = sqrt(2 ln 2 / pi) B = 0.664 B for flicker (bias instability) noise, IEEE Std 952.
constexpr double kFlickerFloor = 0.664;

struct Channel {
  std::string name;  // gyro_x ... accel_z
  std::string unit;  // rad/s or m/s^2
  std::vector<double> rate;
  std::vector<ch::AllanPoint> curve;
  ch::AllanNoiseFit fit;
  double bias_instability = 0.0;  // min adev / 0.664
  double tau_at_min_s = 0.0;
  // The minimum is the curve's last point: no flat part was reached, so B is only a bound.
  bool bias_instability_upper_bound = false;
};

std::optional<std::pair<double, double>> parse_range(std::string_view text) {
  const std::size_t c = text.find(':');
  if (c == std::string_view::npos) return std::nullopt;
  double a = 0, b = 0;
  const auto ra = std::from_chars(text.data(), text.data() + c, a);
  const auto rb = std::from_chars(text.data() + c + 1, text.data() + text.size(), b);
  if (ra.ec != std::errc() || ra.ptr != text.data() + c || rb.ec != std::errc() ||
      rb.ptr != text.data() + text.size() || !(a >= 0) || !(b > a))
    return std::nullopt;
  return std::make_pair(a, b);
}

std::string range_problem(std::string_view v) {
  return parse_range(v) ? "" : "expects START:END in seconds from the first sample, 0 <= START < END";
}

void analyse(Channel& c, double tau0_s) {
  c.curve = ch::overlapping_adev_curve(c.rate, tau0_s);
  // Least squares of the white (slope -1/2, N = sigma(1 s)) and rate random walk (slope +1/2,
  // K = sigma(3 s)) terms over the points whose relative error is below 30 %.
  c.fit = ch::fit_allan_noise(c.curve);
  const auto m = std::min_element(c.curve.begin(), c.curve.end(),
                                  [](const ch::AllanPoint& a, const ch::AllanPoint& b) { return a.adev < b.adev; });
  c.bias_instability = m->adev / kFlickerFloor;
  c.tau_at_min_s = m->tau_s;
  c.bias_instability_upper_bound = m + 1 == c.curve.end();
}

std::string sci(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4e", x);
  return buf;
}

}  // namespace

void add_allan(CommandSet& cmds) {
  Command& c = cmds.add("allan", "IMU noise characterisation (overlapping Allan deviation) and a Kalibr imu.yaml");
  c.description(
      "Computes the overlapping Allan deviation of each gyro and accelerometer axis on a log grid of\n"
      "tau (10 per decade, up to a quarter of the record), fits the white-noise density N (the slope\n"
      "-1/2 line, read at tau = 1 s) and the rate random walk K (slope +1/2, read at tau = 3 s), and\n"
      "takes the bias instability as the curve's minimum / 0.664. Record a still IMU for hours for K.\n"
      "Writes allan.json (curves and figures per axis), allan.png (log-log, fitted lines) and imu.yaml\n"
      "(Kalibr's keys, the largest axis of each sensor) into --out.");
  c.positional("FILE", "otsimu imu.csv (default), a generic CSV (--columns) or `t x y z` text (--text)");
  c.option("rate", "HZ", "sample rate (tau0 = 1 / rate)").required().number(0, 1e6, true);
  c.option("columns", "SPEC", "column mapping of a generic CSV with gyro and accel (scenarios/README.md)");
  c.option("sensor", "ID", "which IMU of an otsimu imu.csv").choices({"I1", "I2"}).default_value("I2");
  c.option("text", "KIND", "FILE is `t x y z` text of one sensor").choices({"gyro", "accel"});
  c.option("scale", "K", "--text values per SI unit (raw counts per rad/s or per m/s^2)").number(0, 1e12, true).default_value("1");
  c.option("range", "START:END", "use only the samples in this time range [s from the first]").check(range_problem);
  c.option("rostopic", "TOPIC", "rostopic written into imu.yaml").default_value("/imu0");
  c.option("out", "DIR", "output folder").required().short_name('o');
  c.epilog("examples:\n  otsimu allan still/imu.csv --rate 100 --out out/allan\n"
           "  otsimu allan ../shared/data/xsens-multipose/xsens_gyro.txt --text gyro --scale 4778 \\\n"
           "      --range 0:50 --rate 100 --out out/xsens-allan");
}

int run_allan(const Args& args) {
  const std::string file = args.get("FILE");
  const double rate_hz = args.get_double("rate");
  std::vector<TimeNs> t;
  std::vector<Vec3> gyro, accel;
  std::vector<recording::ReadReport> reports;
  if (args.has("text")) {
    if (args.has("columns")) throw UsageError("otsimu allan: give --text or --columns, not both");
    const recording::ImuTextSeries s = recording::read_imu_text(file);
    const double k = args.get_double("scale");
    t = s.t_ns;
    for (const Vec3& v : s.values) (args.get("text") == "gyro" ? gyro : accel).push_back(v / k);
    reports.push_back(s.report);
  } else {
    const recording::ColumnMapping m = recording::ColumnMapping::parse(
        args.has("columns") ? args.get("columns")
                            : "time=t_ns:ns,gyro=gyro_x,gyro_y,gyro_z:rad/s,accel=accel_x,accel_y,accel_z:m/s2,select=sensor:" +
                                  args.get("sensor"));
    const recording::ImuRecording r = recording::read_imu_csv(file, m, ImuId::I2);
    for (const ImuSample& x : r.samples) {
      t.push_back(x.t_ns);
      gyro.push_back(x.gyro_rad_s);
      accel.push_back(x.accel_m_s2);
    }
    reports.push_back(r.report);
  }
  for (const auto& r : reports)
    if (r.skipped_rows() > 0)
      std::cerr << "otsimu allan: " << file << ": skipped " << r.skipped_rows() << " of " << r.data_rows << " rows:\n"
                << r.summary() << "\n";
  // The time range, then a check that the stamps are as regular as --rate says (Allan variance
  // assumes uniform sampling; skipped rows leave gaps the analysis cannot see).
  std::size_t b = 0, e = t.size();
  if (args.has("range")) {
    const auto [a_s, b_s] = *parse_range(args.get("range"));
    const TimeNs t0 = t.front();
    b = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), t0 + s_to_ns(a_s)) - t.begin());
    e = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), t0 + s_to_ns(b_s)) - t.begin());
  }
  if (e - b < 100)
    throw std::invalid_argument("otsimu allan: " + file + ": only " + std::to_string(e - b) +
                                " samples in range; the Allan deviation needs a long still record");
  const double duration_s = ns_to_s(t[e - 1] - t[b]);
  const double rate_from_stamps = static_cast<double>(e - b - 1) / duration_s;
  if (std::abs(rate_from_stamps / rate_hz - 1.0) > 0.01)
    std::cerr << "otsimu allan: warning: the stamps give " << rate_from_stamps << " Hz on average, --rate says "
              << rate_hz << " Hz; tau is computed from --rate\n";

  std::vector<Channel> channels;
  const auto add = [&](const std::vector<Vec3>& v, const std::string& sensor, const std::string& unit) {
    if (v.empty()) return;
    for (int axis = 0; axis < 3; ++axis) {
      Channel c;
      c.name = sensor + "_" + "xyz"[axis];
      c.unit = unit;
      for (std::size_t i = b; i < e; ++i) c.rate.push_back(v[i][axis]);
      analyse(c, 1.0 / rate_hz);
      channels.push_back(std::move(c));
    }
  };
  add(gyro, "gyro", "rad/s");
  add(accel, "accel", "m/s^2");

  if (interrupted()) throw Interrupted{};  // Ctrl-C during the work: nothing written
  OutputDir out(args.get("out"));
  Json j = Json::object();
  j["file"] = file;
  j["rate_hz"] = rate_hz;
  j["samples"] = e - b;
  j["duration_s"] = duration_s;
  Json cj = Json::object();
  for (const Channel& c : channels) {
    Json x = Json::object();
    x["unit"] = c.unit;
    x["white_noise_density"] = c.fit.white_density;
    x["random_walk"] = c.fit.random_walk;
    x["bias_instability"] = c.bias_instability;
    x["tau_at_minimum_s"] = c.tau_at_min_s;
    x["bias_instability_is_upper_bound"] = c.bias_instability_upper_bound;
    x["fit_points"] = c.fit.points_used;
    std::vector<double> tau, adev, rel;
    for (const auto& p : c.curve) {
      tau.push_back(p.tau_s);
      adev.push_back(p.adev);
      rel.push_back(p.rel_error);
    }
    x["tau_s"] = Json::array_of(tau);
    x["adev"] = Json::array_of(adev);
    x["rel_error"] = Json::array_of(rel);
    cj[c.name] = x;
  }
  j["channels"] = cj;

  // Kalibr takes one figure per sensor: the largest axis (conservative for a filter's noise).
  const auto worst = [&](const std::string& sensor, double ch::AllanNoiseFit::*field) -> std::optional<double> {
    std::optional<double> v;
    for (const Channel& c : channels)
      if (c.name.rfind(sensor, 0) == 0) v = std::max(v.value_or(0.0), c.fit.*field);
    return v;
  };
  std::ostringstream y;
  y.precision(6);
  y << "# Kalibr IMU noise model, `otsimu allan " << file << "` (" << duration_s << " s at " << rate_hz
    << " Hz; the largest axis of each sensor)\n";
  bench::KalibrImu kalibr;
  Json kj = Json::object();
  for (const auto& [sensor, key] : {std::pair<std::string, std::string>{"accel", "accelerometer"}, {"gyro", "gyroscope"}}) {
    const auto n = worst(sensor, &ch::AllanNoiseFit::white_density);
    const auto k = worst(sensor, &ch::AllanNoiseFit::random_walk);
    if (!n) {
      y << "# " << key << "_*: not measured in this file\n";
      continue;
    }
    (sensor == "gyro" ? kalibr.gyroscope_noise_density : kalibr.accelerometer_noise_density) = *n;
    (sensor == "gyro" ? kalibr.gyroscope_random_walk : kalibr.accelerometer_random_walk) = *k;
    kj[key + "_noise_density"] = *n;
    kj[key + "_random_walk"] = *k;
  }
  kalibr.rostopic = args.get("rostopic");
  kalibr.update_rate = rate_hz;
  j["kalibr"] = kj;
  write_text_file(out.file("allan.json"), j.dump() + "\n");
  write_text_file(out.file("imu.yaml"), y.str() + bench::kalibr_imu_yaml(kalibr, 6));

  // The figure: a panel per sensor, the curves and the fitted lines.
  const bool both = !gyro.empty() && !accel.empty();
  plot::Figure fig(both ? 1400 : 800, 650, 1, both ? 2 : 1);
  fig.title("Overlapping Allan deviation: " + std::filesystem::path(file).filename().string());
  int panel = 0;
  for (const std::string sensor : {"gyro", "accel"}) {
    bool any = false;
    for (const Channel& c : channels) any = any || c.name.rfind(sensor, 0) == 0;
    if (!any) continue;
    plot::Axes& ax = fig.axes(0, panel++);
    std::size_t ci = 0;
    for (const Channel& c : channels) {
      if (c.name.rfind(sensor, 0) != 0) continue;
      std::vector<double> tau, adev, white, walk;
      for (const auto& p : c.curve) {
        tau.push_back(p.tau_s);
        adev.push_back(p.adev);
        // sigma = N / sqrt(tau) and sigma = K sqrt(tau / 3): the two fitted asymptotes.
        white.push_back(c.fit.white_density / std::sqrt(p.tau_s));
        walk.push_back(c.fit.random_walk * std::sqrt(p.tau_s / 3.0));
      }
      const plot::Color col = plot::cycle_color(ci++);
      ax.line(tau, adev, c.name, plot::LineStyle{col, 2.0});
      ax.line(tau, white, "N " + sci(c.fit.white_density), plot::LineStyle{col, 1.0, plot::Dash::kDashed});
      if (c.fit.random_walk > 0)
        ax.line(tau, walk, "K " + sci(c.fit.random_walk), plot::LineStyle{col, 1.0, plot::Dash::kDotted});
    }
    ax.xlabel("tau [s]").ylabel(std::string("Allan deviation [") + (sensor == std::string("gyro") ? "rad/s" : "m/s^2") + "]");
    ax.title(sensor).loglog().grid();
  }
  fig.save_png(out.file("allan.png"));
  if (interrupted()) throw Interrupted{};  // the staged files are dropped
  out.commit();

  std::cout << file << ": " << (e - b) << " samples, " << duration_s << " s at " << rate_hz << " Hz\n";
  std::cout << "  channel   N (white) [unit/sqrt(Hz)]   K (random walk) [unit/s/sqrt(Hz)]   B (min/0.664) [unit] at tau\n";
  for (const Channel& c : channels) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "  %-8s  %-27s %-35s %s%s at %.3g s\n", c.name.c_str(), sci(c.fit.white_density).c_str(),
                  sci(c.fit.random_walk).c_str(), c.bias_instability_upper_bound ? "< " : "",
                  sci(c.bias_instability).c_str(), c.tau_at_min_s);
    std::cout << buf;
  }
  if (std::any_of(channels.begin(), channels.end(), [](const Channel& c) { return c.bias_instability_upper_bound; }))
    std::cerr << "otsimu allan: note: \"< B\": the curve still falls at the longest tau; record longer for the flat part\n";
  // K = 0 means the record never reached the random walk's rising part, not that there is none.
  std::vector<std::string> no_walk;
  for (const Channel& c : channels)
    if (!(c.fit.random_walk > 0) || c.bias_instability_upper_bound) no_walk.push_back(c.name);
  if (!no_walk.empty()) {
    std::cerr << "otsimu allan: warning: the record (" << duration_s << " s) is too short for the random walk of";
    for (const std::string& n : no_walk) std::cerr << " " << n;
    std::cerr << ": K there is a lower bound (0 = not seen), and a filter given K = 0 stops learning the bias; record "
                 "for hours, or take K from the datasheet\n";
  }
  std::cerr << "wrote allan.json, allan.png, imu.yaml to " << out.out().string() << "\n";
  return kExitOk;
}

}  // namespace otsimu::cli
