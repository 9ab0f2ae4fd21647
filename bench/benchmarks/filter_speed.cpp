// Speed of one filter step (targets: eskf predict <= 90 ns, update <= 250 ns; gyro predict <= 40 ns;
// paper comparable).
// Steady state: a still marker, gyro = bias + noise, OTS = truth + 0.12 deg noise, taken from
// precomputed tables so that the timed loop holds nothing but filter calls. Update costs are
// timed around the update() call alone (manual time; the clock read adds ~20-30 ns). The frames of
// update/* are exposed at an IMU2 instant, as every frame of a 20 Hz OTS on a 100 Hz IMU without a
// clock offset is (the eskf then needs no prediction step); update/eskf_between_instants times a
// frame 5 ms after one, as a real rig's (and the BROAD twins') are.
#include <benchmark/benchmark.h>

#include <array>
#include <chrono>
#include <memory>
#include <random>
#include <string>

#include "fusion/filters/filters.hpp"
#include "fusion/filters/models.hpp"
#include "fusion/so3.hpp"

namespace {

using namespace otsimu;

constexpr TimeNs kImuDt = 10'000'000;
constexpr int kTable = 4096;

struct Tables {
  std::array<Vec3, kTable> gyro, accel_I1, accel_I2;
  std::array<Quat, kTable> ots;
  Tables() {
    std::mt19937_64 rng(42);
    std::normal_distribution<double> n(0.0, 1.0);
    const double sg = 0.005 * kRadPerDeg / std::sqrt(0.01), so = 0.12 * kRadPerDeg;
    for (int i = 0; i < kTable; ++i) {
      const auto k = static_cast<std::size_t>(i);
      gyro[k] = Vec3(n(rng), n(rng), n(rng)) * sg;
      accel_I1[k] = Vec3(0, 0, kStandardGravity) + 0.02 * Vec3(n(rng), n(rng), n(rng));
      accel_I2[k] = Vec3(0, 0, kStandardGravity) + 0.02 * Vec3(n(rng), n(rng), n(rng));
      ots[k] = so3::exp_quat(Vec3(n(rng), n(rng), n(rng)) * so);
    }
  }
};
const Tables& tables() {
  static const Tables t;
  return t;
}

// A filter fed 10 s of visible data, and the time and index to continue from.
struct Rig {
  std::unique_ptr<Filter> filter;
  TimeNs t = 0;
  std::size_t k = 0;
  TimeNs latency = 0;
  explicit Rig(const char* name, bool scale = false, TimeNs latency_ns = 0) : latency(latency_ns) {
    FilterConfig cfg;
    cfg.eskf.estimate_gyro_scale = scale;
    filter = make_filter(name, cfg, FusionCalibration{});
    for (int i = 0; i < 1000; ++i) {
      imu(false);
      if (i % 5 == 0) ots(true);
    }
  }
  void imu(bool with_i1) {
    t += kImuDt;
    k = (k + 1) % kTable;
    const Tables& tb = tables();
    if (with_i1) filter->predict(ImuSample{t, ImuId::I1, Vec3::Zero(), tb.accel_I1[k]});
    filter->predict(ImuSample{t, ImuId::I2, tb.gyro[k], tb.accel_I2[k]});
  }
  void ots(bool visible) {
    OtsSample s;
    s.t_ns = t - latency;
    s.arrival_ns = t;
    s.visible = visible;
    s.spheres_seen = visible ? 4 : 0;
    s.q_OM = tables().ots[k];
    filter->update(s);
  }
};

void predict(benchmark::State& state, const char* name, bool scale) {
  Rig rig(name, scale);
  for (auto _ : state) rig.imu(false);
  state.SetItemsProcessed(state.iterations());
}

// IMU1 + IMU2 at one instant while occluded: the eskf's tilt path (one update per 0.5 s).
void predict_pair_occluded(benchmark::State& state, const char* name) {
  Rig rig(name);
  rig.ots(false);
  for (auto _ : state) rig.imu(true);
}

void update(benchmark::State& state, const char* name, bool scale, TimeNs latency) {
  Rig rig(name, scale, latency);
  for (auto _ : state) {
    rig.imu(false);
    OtsSample s;
    s.t_ns = rig.t - latency;
    s.arrival_ns = rig.t;
    s.visible = true;
    s.spheres_seen = 4;
    s.q_OM = tables().ots[rig.k];
    const auto t0 = std::chrono::steady_clock::now();
    rig.filter->update(s);
    const auto t1 = std::chrono::steady_clock::now();
    state.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
  }
}

// predict + update at 100 Hz (an OTS frame with every IMU sample): plain wall time.
void predict_and_update(benchmark::State& state, const char* name) {
  Rig rig(name);
  for (auto _ : state) {
    rig.imu(false);
    rig.ots(true);
  }
}

void estimate(benchmark::State& state, const char* name) {
  Rig rig(name);
  for (auto _ : state) benchmark::DoNotOptimize(rig.filter->estimate());
}

// The parts of a predict step alone, on the same gyro table (a step depends on the previous one, as
// in the filters): the quaternion integration q' = unit(q Exp(R_MI2 omega dt)) only, and
// models::rotate_by_body_rate, which adds the Jacobian A that the eskf and gyro covariances need.
// A predict's cost beyond these is its covariance and bookkeeping.
void step(benchmark::State& state, bool with_jacobian) {
  const Tables& tb = tables();
  Quat q = Quat::Identity();
  Mat3 R_MI2 = Mat3::Identity();
  benchmark::DoNotOptimize(R_MI2);  // runtime data, as the filters' calibration is
  std::size_t k = 0;
  for (auto _ : state) {
    k = (k + 1) % kTable;
    if (with_jacobian) {
      const models::RotationStep r = models::rotate_by_body_rate(q, R_MI2, tb.gyro[k], ns_to_s(kImuDt));
      q = r.q_OM;
      benchmark::DoNotOptimize(r.A);
    } else {
      q = (q * models::exp_quat_small(R_MI2 * tb.gyro[k] * ns_to_s(kImuDt))).normalized();
      benchmark::DoNotOptimize(q);
    }
  }
}

}  // namespace

BENCHMARK_CAPTURE(step, integrate_quaternion, false);
BENCHMARK_CAPTURE(step, rotate_by_body_rate, true);
BENCHMARK_CAPTURE(predict, eskf, "eskf", false);
BENCHMARK_CAPTURE(predict, eskf_scale, "eskf", true);
BENCHMARK_CAPTURE(predict, paper, "paper", false);
BENCHMARK_CAPTURE(predict, gyro, "gyro", false);
BENCHMARK_CAPTURE(predict_pair_occluded, eskf, "eskf");
BENCHMARK_CAPTURE(update, eskf, "eskf", false, 0)->UseManualTime();
BENCHMARK_CAPTURE(update, eskf_scale, "eskf", true, 0)->UseManualTime();
BENCHMARK_CAPTURE(update, eskf_latency_30ms, "eskf", false, 30'000'000)->UseManualTime();
BENCHMARK_CAPTURE(update, eskf_between_instants, "eskf", false, 5'000'000)->UseManualTime();
BENCHMARK_CAPTURE(update, paper, "paper", false, 0)->UseManualTime();
BENCHMARK_CAPTURE(update, gyro, "gyro", false, 0)->UseManualTime();
BENCHMARK_CAPTURE(predict_and_update, eskf, "eskf");
BENCHMARK_CAPTURE(predict_and_update, paper, "paper");
BENCHMARK_CAPTURE(estimate, eskf, "eskf");

BENCHMARK_MAIN();
