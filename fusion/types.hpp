#pragma once
// Shared sample structs and fixed-size aliases: the contract between the simulator, recorded-data
// readers and the fusion core. SI units throughout; timestamps are int64 nanoseconds.
//
// Frame names (docs/DESIGN.md section 3): R_AB rotates vectors from frame B into frame A (the paper's
// R_B^A); p_AB_A is B's origin seen from A, expressed in A. W world, O OTS camera, M marker,
// I1 IMU on the OTS, I2 IMU on the marker, S stage platter, T instrument tip.
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace otsimu {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;  // Eigen stores [x y z w]; MuJoCo [w x y z]: see so3.hpp

using TimeNs = std::int64_t;

inline constexpr double kStandardGravity = 9.80665;  // g0 [m/s^2]
inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegPerRad = 180.0 / kPi;
inline constexpr double kRadPerDeg = kPi / 180.0;
inline constexpr TimeNs kNsPerS = 1'000'000'000;

constexpr double ns_to_s(TimeNs t) { return static_cast<double>(t) * 1e-9; }
// Rounds to the nearest nanosecond so that 0.01 s is exactly 10'000'000 ns.
constexpr TimeNs s_to_ns(double t) {
  return static_cast<TimeNs>(t >= 0 ? t * 1e9 + 0.5 : t * 1e9 - 0.5);
}

enum class ImuId : std::uint8_t { I1 = 1, I2 = 2 };  // I1 on the OTS, I2 on the marker

// One IMU reading, in that IMU's own sensor frame. Accelerometers report specific force
// (+g0 up at rest), gyroscopes angular velocity of the sensor relative to inertial space.
struct ImuSample {
  TimeNs t_ns = 0;
  ImuId imu = ImuId::I2;
  Vec3 gyro_rad_s = Vec3::Zero();
  Vec3 accel_m_s2 = Vec3::Zero();
};

// One OTS frame. `t_ns` is when the cameras exposed (what the filter must use); `arrival_ns` is
// when the host received it (t_ns + latency). Occluded frames are kept, with visible == false,
// so a stream says when the tracker looked and did not see.
struct OtsSample {
  TimeNs t_ns = 0;
  TimeNs arrival_ns = 0;
  bool visible = false;
  std::uint8_t spheres_seen = 0;  // how many fiducials the tracker saw (needs >= 3)
  Quat q_OM = Quat::Identity();   // R_OM, marker in OTS frame
  Vec3 p_OM_O = Vec3::Zero();     // marker origin in OTS frame [m]
};

}  // namespace otsimu
