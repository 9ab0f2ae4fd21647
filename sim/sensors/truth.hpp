#pragma once
// Ground truth at the physics rate: what the sensor models corrupt and the metrics compare with.
// Filled by the MuJoCo world (sim/) or by an analytic trajectory (tests), so sensor models never
// need MuJoCo.
#include <array>
#include <atomic>
#include <cstdint>
#include <exception>
#include <vector>

#include "fusion/types.hpp"

namespace otsimu {

struct TruthSample {
  TimeNs t_ns = 0;
  Quat q_OM = Quat::Identity();   // R_OM
  Vec3 p_OM_O = Vec3::Zero();     // marker origin in O [m]
  Quat q_OI1 = Quat::Identity();  // R_OI1
  Quat q_OI2 = Quat::Identity();  // R_OI2 = R_OM * R_MI2
  Vec3 omega_I1_I1 = Vec3::Zero();  // inertial angular velocity of IMU1, in I1 [rad/s]
  Vec3 omega_I2_I2 = Vec3::Zero();  // inertial angular velocity of IMU2, in I2 [rad/s]
  Vec3 f_I1_I1 = Vec3::Zero();      // specific force at IMU1, in I1 [m/s^2] (+g0 up at rest)
  Vec3 f_I2_I2 = Vec3::Zero();      // specific force at IMU2, in I2 [m/s^2]
  Vec3 p_OT_O = Vec3::Zero();       // instrument tip in O [m]
  double stage_angle_rad = 0.0;
  // Line of sight: bit i set when sphere i is seen from both OTS lenses. 0xF when not computed.
  std::uint8_t sphere_visible_mask = 0xF;
};

// Fixed geometry of the rig, as the simulator built it.
struct RigGeometry {
  std::array<Vec3, 4> sphere_centres_M{};  // fiducial centres in the marker frame [m]
  Quat q_MI2 = Quat::Identity();           // true R_MI2
  Vec3 p_MT_M = Vec3::Zero();              // true tip offset in M [m]
  Vec3 stage_axis_O = Vec3::UnitZ();       // rotation axis of the platter, in O (for reports)
  Vec3 gravity_dir_O = -Vec3::UnitZ();     // direction of gravity in O while the OTS is still
};

struct TruthTrajectory {
  TimeNs dt_ns = 1'000'000;          // physics step
  RigGeometry rig;
  std::vector<TruthSample> samples;  // samples[k].t_ns == k * dt_ns
};

// A truth trajectory being recorded, as another thread sees it (sim::record_truth publishes to
// it, sensors::write_truth_csv writes the samples meanwhile): the first count of the samples at
// data() are complete and never change again. The recorder publishes with release order, and a
// reader's acquire load of the count makes those samples visible.
//
// Lifetime: the storage, and the TruthProgress itself, must outlive every reader thread (join
// it). A successful recording hands its storage on (a std::vector keeps its buffer when moved)
// to an owner that joins the reader before freeing it. On every path that frees the storage
// early (a failure), its owner first calls abandon(), which tells the readers to stop (they see
// `abandoned`) and waits until none is left reading.
class TruthProgress {
 public:
  struct Seen {
    std::size_t count;
    bool finished;   // the recording has ended: no sample will follow
    bool abandoned;  // ... and failed: count is 0, the storage is about to be freed
  };
  // Recorder: the storage (fixed for the recording: reserved up front), then the count so far.
  void start(const TruthSample* data) noexcept { data_.store(data, std::memory_order_relaxed); }
  void publish(std::size_t count) noexcept { set(count); }
  void finish(std::size_t count) noexcept { set(count | kFinished); }
  // The storage is about to be freed: finished with no sample, then wait for the readers to go.
  void abandon() noexcept {
    set(kFinished | kAbandoned);
    for (int r = readers_.load(); r != 0; r = readers_.load()) readers_.wait(r);
  }
  // The owner's guard: abandons `progress` (if any) when its scope is left by an exception.
  // Declare it after the storage, so that it runs before the storage is freed.
  class AbandonOnUnwind {
   public:
    explicit AbandonOnUnwind(TruthProgress* progress) noexcept : progress_(progress) {}
    ~AbandonOnUnwind() {
      if (progress_ && std::uncaught_exceptions() > exceptions_) progress_->abandon();
    }
    AbandonOnUnwind(const AbandonOnUnwind&) = delete;
    AbandonOnUnwind& operator=(const AbandonOnUnwind&) = delete;

   private:
    TruthProgress* progress_;
    int exceptions_ = std::uncaught_exceptions();
  };

  // Reader: one Reading for the whole time a thread reads the samples.
  class Reading {
   public:
    explicit Reading(const TruthProgress& p) noexcept : p_(p) { p_.readers_.fetch_add(1); }
    ~Reading() {
      p_.readers_.fetch_sub(1);
      p_.readers_.notify_all();
    }
    Reading(const Reading&) = delete;
    Reading& operator=(const Reading&) = delete;
    // Blocks until more than `seen` samples are complete or the recording has finished.
    Seen wait_beyond(std::size_t seen) const noexcept {
      std::uint64_t v = p_.state_.load();
      while (v == seen) {  // not finished (the flag makes the value differ), nothing new
        p_.state_.wait(v);
        v = p_.state_.load();
      }
      return {static_cast<std::size_t>(v & ~(kFinished | kAbandoned)), (v & kFinished) != 0, (v & kAbandoned) != 0};
    }
    const TruthSample* data() const noexcept { return p_.data_.load(std::memory_order_relaxed); }

   private:
    const TruthProgress& p_;
  };

 private:
  static constexpr std::uint64_t kFinished = std::uint64_t{1} << 63;
  static constexpr std::uint64_t kAbandoned = std::uint64_t{1} << 62;
  // Sequentially consistent, with the readers' count: a reader that registers after abandon()
  // looked for readers sees the abandoned state, one that registered before is waited for.
  void set(std::uint64_t v) noexcept {
    state_.store(v);
    state_.notify_all();
  }
  std::atomic<const TruthSample*> data_{nullptr};
  std::atomic<std::uint64_t> state_{0};
  mutable std::atomic<int> readers_{0};
};

// The truth of a sequence of static poses (the calibration's): constant over each pose's interval
// [start_ns, end_ns), and not defined between them (the moves, from which no reading is used).
// One settled sample per pose stands for thousands of identical physics steps.
struct StaticPoseTruth {
  TimeNs start_ns = 0;
  TimeNs end_ns = 0;
  TruthSample sample;  // sample.t_ns == start_ns
  std::int64_t settle_steps = 0;  // physics steps the servos took to come to rest (a diagnostic)
};
struct StaticTruth {
  RigGeometry rig;
  std::vector<StaticPoseTruth> poses;  // in time order, not overlapping
  TimeNs duration_ns = 0;              // of the whole sequence, moves included
};

}  // namespace otsimu
