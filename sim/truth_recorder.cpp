#include "sim/truth_recorder.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "fusion/so3.hpp"

namespace otsimu::sim {
namespace {

using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

Vec3 vec3(const double* p) { return Vec3(p[0], p[1], p[2]); }
Mat3 mat3(const double* rowmajor9) { return Eigen::Map<const RowMat3>(rowmajor9); }

// What the IMU read-outs need from the kinematic tree above one site.
struct ImuChain {
  int site = -1;
  int body = -1;
  std::vector<int> hinges;  // hinge joints between the site's body and the world
};

ImuChain make_chain(const mjModel* m, int site, const std::string& model_name) {
  ImuChain c;
  c.site = site;
  c.body = m->site_bodyid[site];
  for (int b = c.body; b > 0; b = m->body_parentid[b]) {
    for (int j = m->body_jntadr[b]; j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
      if (m->jnt_type[j] == mjJNT_HINGE) {
        c.hinges.push_back(j);
      } else if (m->jnt_type[j] != mjJNT_SLIDE) {
        throw std::invalid_argument("model '" + model_name + "': the truth recorder handles hinge and slide joints above the IMU sites only; joint " +
                                    std::to_string(j) + " has type " + std::to_string(m->jnt_type[j]));
      }
    }
  }
  return c;
}

// Restores the model's disable flags when recording ends, however it ends.
class DisableFlagsGuard {
 public:
  DisableFlagsGuard(mjModel* m, int add) : m_(m), saved_(m->opt.disableflags) { m_->opt.disableflags |= add; }
  ~DisableFlagsGuard() { m_->opt.disableflags = saved_; }
  DisableFlagsGuard(const DisableFlagsGuard&) = delete;
  DisableFlagsGuard& operator=(const DisableFlagsGuard&) = delete;

 private:
  mjModel* m_;
  int saved_;
};

std::string pose_problem(const OtsPose& p) {
  if (!p.p_WO_W.allFinite()) return "position not finite";
  if (!p.q_WO.coeffs().allFinite() || std::abs(p.q_WO.norm() - 1.0) > 1e-6) {
    return "quaternion not unit (norm " + std::to_string(p.q_WO.norm()) + ")";
  }
  return {};
}

// The OTS schedule both recorders take: a valid initial pose and changes in time order (the
// pose at t is the last change at or before t).
void validate_ots_schedule(const char* owner, const std::optional<OtsPose>& ots,
                           const std::vector<OtsPoseChange>& ots_changes) {
  const std::string who(owner);
  if (ots) {
    const std::string why = pose_problem(*ots);
    if (!why.empty()) throw std::invalid_argument(who + ": ots: " + why);
  }
  for (std::size_t i = 0; i < ots_changes.size(); ++i) {
    const std::string why = pose_problem(ots_changes[i].pose);
    if (!why.empty()) throw std::invalid_argument(who + ": ots_changes[" + std::to_string(i) + "]: " + why);
    if (i > 0 && ots_changes[i].t_ns < ots_changes[i - 1].t_ns) {
      throw std::invalid_argument(who + ": ots_changes must be in time order; [" + std::to_string(i) +
                                  "].t_ns = " + std::to_string(ots_changes[i].t_ns) + " < " +
                                  std::to_string(ots_changes[i - 1].t_ns));
    }
  }
}

}  // namespace

void TruthRecordOptions::validate() const {
  if (duration_ns < 0) throw std::invalid_argument("TruthRecordOptions: duration_ns must be >= 0; got " + std::to_string(duration_ns));
  if (warmup_ns < 0) throw std::invalid_argument("TruthRecordOptions: warmup_ns must be >= 0; got " + std::to_string(warmup_ns));
  if (line_of_sight_period_ns <= 0) {
    throw std::invalid_argument("TruthRecordOptions: line_of_sight_period_ns must be > 0; got " +
                                std::to_string(line_of_sight_period_ns));
  }
  validate_ots_schedule("TruthRecordOptions", ots, ots_changes);
  for (std::size_t i = 0; i < hand.size(); ++i) {
    if (!hand[i].p_W.allFinite()) throw std::invalid_argument("TruthRecordOptions: hand[" + std::to_string(i) + "].p_W is not finite");
    if (i > 0 && hand[i].t_ns < hand[i - 1].t_ns) {
      throw std::invalid_argument("TruthRecordOptions: hand waypoints must be in time order; [" + std::to_string(i) +
                                  "].t_ns = " + std::to_string(hand[i].t_ns) + " < " + std::to_string(hand[i - 1].t_ns));
    }
  }
}

Vec3 hand_position_at(const std::vector<HandWaypoint>& w, TimeNs t_ns, const Vec3& park) {
  if (w.empty()) return park;
  if (t_ns <= w.front().t_ns) return w.front().p_W;
  if (t_ns >= w.back().t_ns) return w.back().p_W;
  // First waypoint after t: w[i].t <= t < w[i+1].t, so the interval has a positive length.
  const auto it = std::upper_bound(w.begin(), w.end(), t_ns, [](TimeNs t, const HandWaypoint& p) { return t < p.t_ns; });
  const HandWaypoint& b = *it;
  const HandWaypoint& a = *(it - 1);
  const double s = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  return a.p_W + s * (b.p_W - a.p_W);
}

TruthTrajectory record_truth(World& world, const StageTrajectory& trajectory, const TruthRecordOptions& options) {
  Testbed testbed(world);
  return record_truth(testbed, trajectory, options);
}

TruthTrajectory record_truth(Testbed& testbed, const StageTrajectory& trajectory, const TruthRecordOptions& options) {
  TruthTrajectory truth;
  record_truth(testbed, trajectory, options, truth);
  return truth;
}

namespace {

// Reads one truth sample out of the World around a physics step: the kinematics, velocities and
// qacc of t_k that mj_step computes before it integrates. One home for the read-out that both the
// dense recorder and the static poses use.
class StepSampler {
 public:
  StepSampler(Testbed& testbed, bool mujoco_sensors)
      : tb_(testbed), m_(testbed.world().mutable_model()), d_(testbed.world().mutable_data()),
        id_(testbed.ids()), chain1_(make_chain(m_, id_.imu1, testbed.world().name())),
        chain2_(make_chain(m_, id_.imu2, testbed.world().name())), mujoco_sensors_(mujoco_sensors),
        qvel_before_(static_cast<std::size_t>(m_->nv)) {
    // Bodies whose cacc the specific force needs: both chains up to the world, parents first.
    for (const int site_body : {chain1_.body, chain2_.body}) {
      for (int b = site_body; b > 0; b = m_->body_parentid[b]) acc_bodies_.push_back(b);
    }
    std::sort(acc_bodies_.begin(), acc_bodies_.end());
    acc_bodies_.erase(std::unique(acc_bodies_.begin(), acc_bodies_.end()), acc_bodies_.end());
    gravity_on_ = (m_->opt.disableflags & mjDSBL_GRAVITY) == 0;
  }

  // Steps the world once and fills `s` with the state of the instant before the step (t_ns).
  void step_and_sample(TimeNs t_ns, TruthSample& s) {
    std::copy(d_->qvel, d_->qvel + m_->nv, qvel_before_.begin());
    const double stage_angle = d_->qpos[id_.qpos[0]];
    tb_.world().step();  // kinematics, velocities and qacc of t_k; qpos and qvel now at t_k+1
    s.t_ns = t_ns;
    s.stage_angle_rad = stage_angle;
    const Quat q_WO = so3::quat_from_wxyz(d_->xquat + 4 * id_.ots_body);
    const Quat q_OW = q_WO.conjugate();
    const Mat3 R_OW = mat3(d_->xmat + 9 * id_.ots_body).transpose();
    const Vec3 p_WO_W = vec3(d_->xpos + 3 * id_.ots_body);
    s.q_OM = (q_OW * so3::quat_from_wxyz(d_->xquat + 4 * id_.marker_body)).normalized();
    s.p_OM_O = R_OW * (vec3(d_->xpos + 3 * id_.marker_body) - p_WO_W);
    s.p_OT_O = R_OW * (vec3(d_->site_xpos + 3 * id_.tip) - p_WO_W);
    auto site_quat_O = [&](const ImuChain& c) {
      return (q_OW * so3::quat_from_wxyz(d_->xquat + 4 * c.body) * so3::quat_from_wxyz(m_->site_quat + 4 * c.site))
          .normalized();
    };
    s.q_OI1 = site_quat_O(chain1_);
    s.q_OI2 = site_quat_O(chain2_);
    if (mujoco_sensors_) {
      s.f_I1_I1 = vec3(d_->sensordata + id_.imu1_accel_adr);
      s.f_I2_I2 = vec3(d_->sensordata + id_.imu2_accel_adr);
      s.omega_I1_I1 = vec3(d_->sensordata + id_.imu1_gyro_adr);
      s.omega_I2_I2 = vec3(d_->sensordata + id_.imu2_gyro_adr);
      return;
    }
    // cacc = cacc_parent + cdof_dot qvel + cdof qacc with the world at -gravity: the forward
    // pass of mj_rnePostConstraint (engine_core_smooth.c), for the bodies above the IMUs only.
    for (int i = 0; i < 6; ++i) d_->cacc[i] = 0.0;
    if (gravity_on_) {
      for (int i = 0; i < 3; ++i) d_->cacc[3 + i] = -m_->opt.gravity[i];
    }
    for (const int b : acc_bodies_) {
      double* acc = d_->cacc + 6 * b;
      const double* parent = d_->cacc + 6 * m_->body_parentid[b];
      for (int i = 0; i < 6; ++i) acc[i] = parent[i];
      for (int v = m_->body_dofadr[b]; v < m_->body_dofadr[b] + m_->body_dofnum[b]; ++v) {
        const double qv = qvel_before_[static_cast<std::size_t>(v)];
        const double qa = d_->qacc[v];
        for (int i = 0; i < 6; ++i) acc[i] += d_->cdof_dot[6 * v + i] * qv + d_->cdof[6 * v + i] * qa;
      }
    }
    s.f_I1_I1 = specific_force(chain1_);
    s.f_I2_I2 = specific_force(chain2_);
    s.omega_I1_I1 = omega(chain1_);
    s.omega_I2_I2 = omega(chain2_);
  }

 private:
  Vec3 specific_force(const ImuChain& c) const {
    double res[6];
    mj_objectAcceleration(m_, d_, mjOBJ_SITE, c.site, res, 1);
    return Vec3(res[3], res[4], res[5]);
  }
  Vec3 omega(const ImuChain& c) const {
    Vec3 w_W = Vec3::Zero();
    for (const int j : c.hinges) {
      const int v = m_->jnt_dofadr[j];
      w_W += vec3(d_->xaxis + 3 * j) * (0.5 * (qvel_before_[static_cast<std::size_t>(v)] + d_->qvel[v]));
    }
    return Vec3(mat3(d_->site_xmat + 9 * c.site).transpose() * w_W);
  }

  Testbed& tb_;
  mjModel* m_;
  mjData* d_;
  const Testbed::Ids& id_;
  ImuChain chain1_, chain2_;
  bool mujoco_sensors_;
  std::vector<double> qvel_before_;
  std::vector<int> acc_bodies_;
  bool gravity_on_ = true;
};

// The rig as the truth reports it: the testbed's geometry, with the O-frame directions of the OTS
// pose at t = 0 (not of a later change).
RigGeometry rig_at_start(const Testbed& testbed, const OtsPose& pose_at_0) {
  const World& world = testbed.world();
  RigGeometry rig = testbed.rig_geometry();
  const Mat3 R_OW0 = pose_at_0.q_WO.toRotationMatrix().transpose();
  const Vec3 g = vec3(world.model()->opt.gravity);
  rig.stage_axis_O = (R_OW0 * vec3(world.data()->xaxis + 3 * testbed.ids().joint[0])).normalized();
  if (g.norm() > 0) rig.gravity_dir_O = R_OW0 * g.normalized();
  return rig;
}

OtsPose ots_pose_at(const std::optional<OtsPose>& initial, const std::vector<OtsPoseChange>& changes, TimeNs t,
                    const Testbed& testbed) {
  OtsPose at = initial ? *initial : testbed.model_ots_pose();
  for (const OtsPoseChange& c : changes) {
    if (c.t_ns <= t) at = c.pose;
  }
  return at;
}

// Asks the kernel for huge pages (2 MiB) under a large buffer that is about to be written for the
// first time. Each fresh 4 KiB page costs a page fault on first touch: for a 60 s recording
// (19 MB) that was about a tenth of `otsimu simulate`'s time on this VM. Only advice: where the
// kernel does not offer them (transparent_hugepage = never), nothing changes.
void advise_huge_pages(const void* data, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const auto begin = (reinterpret_cast<std::uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) (void)madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

std::string when(TimeNs t_ns, bool warmup) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "record_truth: physics failed at recording time t = %.6f s%s: ", ns_to_s(t_ns),
                warmup ? " (warm-up)" : "");
  return buf;
}

}  // namespace

void record_truth(Testbed& testbed, const StageTrajectory& trajectory, const TruthRecordOptions& options,
                  TruthTrajectory& truth) {
  // A reader of options.progress learns of the end on every path out: finish() at the end, and
  // on a failure (the caller may free the samples) abandon(), which stops the readers first.
  const TruthProgress::AbandonOnUnwind abandon_on_failure(options.progress);
  options.validate();
  World& world = testbed.world();
  const TimeNs dt = world.timestep_ns();
  const std::int64_t n_samples = options.duration_ns / dt + 1;
  const std::int64_t n_warmup = options.warmup_ns / dt;
  if (options.line_of_sight_period_ns % dt != 0) {
    throw std::invalid_argument("TruthRecordOptions: line_of_sight_period_ns (" + std::to_string(options.line_of_sight_period_ns) +
                                ") must be a whole number of physics steps (" + std::to_string(dt) + " ns)");
  }
  const std::int64_t los_every = options.line_of_sight_period_ns / dt;
  std::uint8_t los_mask = 0xF;

  world.reset();
  mjModel* m = world.mutable_model();
  StepSampler sampler(testbed, options.mujoco_sensors);
  std::optional<DisableFlagsGuard> sensors_off;
  if (!options.mujoco_sensors) sensors_off.emplace(m, mjDSBL_SENSOR);

  // Initial state at the start of the warm-up.
  const TimeNs t_start = -n_warmup * dt;
  testbed.set_ots_pose(options.ots ? *options.ots : testbed.model_ots_pose());
  std::size_t next_change = 0;
  auto apply_ots_changes = [&](TimeNs t) {
    while (next_change < options.ots_changes.size() && options.ots_changes[next_change].t_ns <= t) {
      testbed.set_ots_pose(options.ots_changes[next_change].pose);
      ++next_change;
    }
  };
  apply_ots_changes(t_start);
  const Vec3 park = testbed.hand_park_position_W();
  testbed.set_hand_position(hand_position_at(options.hand, t_start, park));
  testbed.set_joint_state(trajectory.evaluate(t_start));
  world.forward();

  truth.samples.clear();
  truth.dt_ns = dt;
  truth.samples.reserve(static_cast<std::size_t>(n_samples));
  advise_huge_pages(truth.samples.data(), truth.samples.capacity() * sizeof(TruthSample));
  // The reservation holds every sample: the storage never moves while a reader follows it.
  if (options.progress) options.progress->start(truth.samples.data());
  constexpr std::size_t kPublishEvery = 1000;

  std::int64_t k = -n_warmup;
  try {
    for (; k < n_samples; ++k) {
      const TimeNs t = k * dt;
      testbed.set_reference(trajectory.evaluate(t));
      apply_ots_changes(t);
      if (!options.hand.empty()) testbed.set_hand_position(hand_position_at(options.hand, t, park));
      if (k < 0) {
        world.step();
        continue;
      }
      TruthSample& s = truth.samples.emplace_back();
      sampler.step_and_sample(t, s);
      if (options.line_of_sight && k % los_every == 0) los_mask = testbed.line_of_sight_mask();
      s.sphere_visible_mask = los_mask;
      if (options.progress && truth.samples.size() % kPublishEvery == 0) options.progress->publish(truth.samples.size());
    }
  } catch (const MujocoError& e) {
    // The World counts time from its reset; say where this was on the recording's clock too.
    throw MujocoError(when(k * dt, k < 0) + std::string(e.what()));
  }
  truth.rig = rig_at_start(testbed, ots_pose_at(options.ots, options.ots_changes, 0, testbed));
  if (options.progress) options.progress->finish(truth.samples.size());
}

void StaticPoseOptions::validate() const {
  if (!(max_settle_s > 0) || !std::isfinite(max_settle_s)) {
    throw std::invalid_argument("StaticPoseOptions: max_settle_s must be finite and > 0; got " + std::to_string(max_settle_s));
  }
  if (!(still_rad_s > 0) || !std::isfinite(still_rad_s)) {
    throw std::invalid_argument("StaticPoseOptions: still_rad_s must be finite and > 0; got " + std::to_string(still_rad_s));
  }
  validate_ots_schedule("StaticPoseOptions", ots, ots_changes);
}

StaticTruth record_static_poses(Testbed& testbed, const CalibrationSequence& sequence, const StaticPoseOptions& options) {
  options.validate();
  World& world = testbed.world();
  const TimeNs dt = world.timestep_ns();
  world.reset();
  mjModel* m = world.mutable_model();
  const mjData* d = world.data();
  StepSampler sampler(testbed, false);
  DisableFlagsGuard sensors_off(m, mjDSBL_SENSOR);
  const Vec3 park = testbed.hand_park_position_W();

  StaticTruth out;
  out.duration_ns = sequence.duration_ns();
  out.poses.reserve(sequence.poses().size());
  for (const CalibrationPose& p : sequence.poses()) {
    testbed.set_ots_pose(ots_pose_at(options.ots, options.ots_changes, p.move_start_ns, testbed));
    testbed.set_hand_position(park);
    // Start at the commanded angles at rest; the servos then sag under gravity to their
    // equilibrium. Step until the joints are still, within the time the sequence gives the pose
    // before it records (move + settle).
    testbed.set_joint_state(p.reference);
    testbed.set_reference(p.reference);
    world.forward();
    const std::int64_t max_steps =
        std::max<std::int64_t>(1, std::min(p.record_start_ns - p.move_start_ns, s_to_ns(options.max_settle_s)) / dt);
    std::int64_t steps = 0;
    auto max_rate = [&] {
      double r = 0.0;
      for (int v = 0; v < m->nv; ++v) r = std::max(r, std::abs(d->qvel[v]));
      return r;
    };
    try {
      // At least 10 ms: a start at rest is still for the first step whatever the sag.
      while (steps < max_steps && (steps < 10 || max_rate() > options.still_rad_s)) {
        world.step();
        ++steps;
      }
      if (max_rate() > options.still_rad_s) {
        throw std::runtime_error("calibration pose " + std::to_string(p.index) + " is not still after " +
                                 std::to_string(ns_to_s(steps * dt)) + " s of settling (joint rate " +
                                 std::to_string(max_rate()) + " rad/s > " + std::to_string(options.still_rad_s) +
                                 "); give the poses more settle_s");
      }
      StaticPoseTruth& pose = out.poses.emplace_back();
      pose.start_ns = p.record_start_ns;
      pose.end_ns = p.record_end_ns;
      sampler.step_and_sample(p.record_start_ns, pose.sample);
      pose.sample.sphere_visible_mask = options.line_of_sight ? testbed.line_of_sight_mask() : std::uint8_t{0xF};
      pose.settle_steps = steps;
    } catch (const MujocoError& e) {
      throw MujocoError("record_static_poses: physics failed settling calibration pose " + std::to_string(p.index) + ": " +
                        e.what());
    }
  }
  out.rig = rig_at_start(testbed, ots_pose_at(options.ots, options.ots_changes, 0, testbed));
  return out;
}

}  // namespace otsimu::sim
