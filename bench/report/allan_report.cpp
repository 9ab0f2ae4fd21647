#include "bench/report/allan_report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "bench/report/plot.hpp"
#include "bench/scenario/scenario.hpp"

namespace otsimu::bench {
namespace {

namespace ch = characterisation;

// sigma_min = sqrt(2 ln 2 / pi) B = 0.664 B for flicker (bias instability) noise, IEEE Std 952.
constexpr double kFlickerFloor = 0.664;

void analyse(AllanChannel& c, double tau0_s) {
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

std::string sci(double x) { return fmt::format("{:.4e}", x); }

bool has_sensor(const AllanStudy& s, const std::string& sensor) {
  for (const AllanChannel& c : s.channels)
    if (c.name.rfind(sensor, 0) == 0) return true;
  return false;
}

// Kalibr takes one figure per sensor: the largest axis (conservative for a filter's noise).
std::optional<double> worst(const AllanStudy& s, const std::string& sensor, double ch::AllanNoiseFit::*field) {
  std::optional<double> v;
  for (const AllanChannel& c : s.channels)
    if (c.name.rfind(sensor, 0) == 0) v = std::max(v.value_or(0.0), c.fit.*field);
  return v;
}

const std::pair<std::string, std::string> kKalibrSensors[] = {{"accel", "accelerometer"}, {"gyro", "gyroscope"}};

}  // namespace

std::vector<AllanChannel> allan_channels(const std::vector<Vec3>& gyro, const std::vector<Vec3>& accel, std::size_t b,
                                         std::size_t e, double rate_hz) {
  std::vector<AllanChannel> channels;
  const auto add = [&](const std::vector<Vec3>& v, const std::string& sensor, const std::string& unit) {
    if (v.empty()) return;
    for (int axis = 0; axis < 3; ++axis) {
      AllanChannel c;
      c.name = sensor + "_" + "xyz"[axis];
      c.unit = unit;
      for (std::size_t i = b; i < e; ++i) c.rate.push_back(v[i][axis]);
      analyse(c, 1.0 / rate_hz);
      channels.push_back(std::move(c));
    }
  };
  add(gyro, "gyro", "rad/s");
  add(accel, "accel", "m/s^2");
  return channels;
}

Json allan_json(const AllanStudy& s) {
  Json j = Json::object();
  j["file"] = s.file;
  j["rate_hz"] = s.rate_hz;
  j["samples"] = s.samples;
  j["duration_s"] = s.duration_s;
  Json cj = Json::object();
  for (const AllanChannel& c : s.channels) {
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
    x["tau_s"] = Json(tau);
    x["adev"] = Json(adev);
    x["rel_error"] = Json(rel);
    cj[c.name] = x;
  }
  j["channels"] = cj;
  Json kj = Json::object();
  for (const auto& [sensor, key] : kKalibrSensors) {
    const auto n = worst(s, sensor, &ch::AllanNoiseFit::white_density);
    const auto k = worst(s, sensor, &ch::AllanNoiseFit::random_walk);
    if (!n) continue;
    kj[key + "_noise_density"] = *n;
    kj[key + "_random_walk"] = *k;
  }
  j["kalibr"] = kj;
  return j;
}

// Written through KalibrImu's field list (the keys the scenario loader reads), 6 digits.
std::string kalibr_imu_yaml(const AllanStudy& s, const std::string& rostopic) {
  std::string y = fmt::format("# Kalibr IMU noise model, `otsimu allan {}` ({:g} s at {:g} Hz; the largest axis of each sensor)\n",
                              s.file, s.duration_s, s.rate_hz);
  KalibrImu kalibr;
  for (const auto& [sensor, key] : kKalibrSensors) {
    const auto n = worst(s, sensor, &ch::AllanNoiseFit::white_density);
    const auto k = worst(s, sensor, &ch::AllanNoiseFit::random_walk);
    if (!n) {
      y += fmt::format("# {}_*: not measured in this file\n", key);
      continue;
    }
    (sensor == "gyro" ? kalibr.gyroscope_noise_density : kalibr.accelerometer_noise_density) = *n;
    (sensor == "gyro" ? kalibr.gyroscope_random_walk : kalibr.accelerometer_random_walk) = *k;
  }
  kalibr.rostopic = rostopic;
  kalibr.update_rate = s.rate_hz;
  return y + bench::kalibr_imu_yaml(kalibr, 6);
}

void plot_allan(const AllanStudy& s, const std::filesystem::path& path, plot::FigureFormat format) {
  const bool both = has_sensor(s, "gyro") && has_sensor(s, "accel");
  plot::Figure fig(both ? 1400 : 800, 650, 1, both ? 2 : 1);
  fig.title("Overlapping Allan deviation: " + std::filesystem::path(s.file).filename().string());
  int panel = 0;
  for (const std::string sensor : {"gyro", "accel"}) {
    if (!has_sensor(s, sensor)) continue;
    plot::Axes& ax = fig.axes(0, panel++);
    std::size_t ci = 0;
    for (const AllanChannel& c : s.channels) {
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
      ax.line(tau, white, "N = " + sci(c.fit.white_density), plot::LineStyle{col, 1.0, plot::Dash::kDashed});
      if (c.fit.random_walk > 0)
        ax.line(tau, walk, "K = " + sci(c.fit.random_walk), plot::LineStyle{col, 1.0, plot::Dash::kDotted});
    }
    ax.xlabel("τ [s]").ylabel(std::string("Allan deviation σ(τ) [") + (sensor == std::string("gyro") ? "rad/s" : "m/s²") + "]");
    ax.title(sensor).loglog().grid();
  }
  fig.save(path, format);
}

std::string allan_table(const AllanStudy& s) {
  std::string t = fmt::format("{}: {} samples, {:g} s at {:g} Hz\n", s.file, s.samples, s.duration_s, s.rate_hz);
  t += "  channel   N (white) [unit/sqrt(Hz)]   K (random walk) [unit/s/sqrt(Hz)]   B (min/0.664) [unit] at tau\n";
  for (const AllanChannel& c : s.channels)
    t += fmt::format("  {:<8}  {:<27} {:<35} {}{} at {:.3g} s\n", c.name, sci(c.fit.white_density), sci(c.fit.random_walk),
                     c.bias_instability_upper_bound ? "< " : "", sci(c.bias_instability), c.tau_at_min_s);
  return t;
}

std::string allan_notes(const AllanStudy& s) {
  std::string n;
  if (std::any_of(s.channels.begin(), s.channels.end(), [](const AllanChannel& c) { return c.bias_instability_upper_bound; }))
    n += "otsimu allan: note: \"< B\": the curve still falls at the longest tau; record longer for the flat part\n";
  // K = 0 means the record never reached the random walk's rising part, not that there is none.
  std::vector<std::string> no_walk;
  for (const AllanChannel& c : s.channels)
    if (!(c.fit.random_walk > 0) || c.bias_instability_upper_bound) no_walk.push_back(c.name);
  if (!no_walk.empty()) {
    n += fmt::format("otsimu allan: warning: the record ({:g} s) is too short for the random walk of", s.duration_s);
    for (const std::string& name : no_walk) n += " " + name;
    n += ": K there is a lower bound (0 = not seen), and a filter given K = 0 stops learning the bias; record "
         "for hours, or take K from the datasheet\n";
  }
  return n;
}

}  // namespace otsimu::bench
