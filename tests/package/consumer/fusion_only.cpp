// Uses the installed fusion core alone (Eigen only): an eskf through a visible second and an
// occluded one, from a known gyro bias. Exit 0 when the estimate is where the maths says.
#include <cmath>
#include <cstdio>

#include "fusion/filters/filters.hpp"
#include "fusion/so3.hpp"

int main() {
  using namespace otsimu;
  FilterConfig cfg;
  auto filter = make_filter("eskf", cfg, FusionCalibration{});
  const Vec3 bias(0.001, -0.002, 0.0005);  // rad/s, the marker at rest
  for (int k = 1; k <= 2000; ++k) {
    const TimeNs t = k * 10'000'000LL;
    ImuSample imu;
    imu.t_ns = t;
    imu.gyro_rad_s = bias;
    imu.accel_m_s2 = Vec3(0, 0, kStandardGravity);
    filter->predict(imu);
    if (k % 5 == 0 && k <= 1000) {  // 20 Hz, visible for 10 s, then occluded
      OtsSample o;
      o.t_ns = t;
      o.arrival_ns = t;
      o.visible = true;
      o.spheres_seen = 4;
      filter->update(o);
    }
  }
  const FilterEstimate e = filter->estimate();
  const double err_deg = so3::angle_between(e.q_OM, Quat::Identity()) * kDegPerRad;
  std::printf("eskf after 10 s occluded: %.4f deg, bias error %.2e rad/s\n", err_deg,
              (e.gyro_bias_I2 - bias).norm());
  return e.initialised && err_deg < 0.05 ? 0 : 1;
}
