#pragma once
// `otsimu allan`: the overlapping Allan deviation of each IMU channel with its fitted noise terms,
// and the outputs: allan.json, the Kalibr imu.yaml, allan.png and the table on stdout.
#include <filesystem>
#include <string>
#include <vector>

#include "bench/io/json.hpp"
#include "bench/report/plot.hpp"
#include "fusion/characterisation/allan.hpp"
#include "fusion/types.hpp"

namespace otsimu::bench {

struct AllanChannel {
  std::string name;  // gyro_x ... accel_z
  std::string unit;  // rad/s or m/s^2
  std::vector<double> rate;
  std::vector<characterisation::AllanPoint> curve;
  characterisation::AllanNoiseFit fit;
  double bias_instability = 0.0;  // min adev / 0.664
  double tau_at_min_s = 0.0;
  // The minimum is the curve's last point: no flat part was reached, so B is only a bound.
  bool bias_instability_upper_bound = false;
};

struct AllanStudy {
  std::string file;  // as given
  double rate_hz = 0.0;
  std::size_t samples = 0;
  double duration_s = 0.0;
  std::vector<AllanChannel> channels;  // gyro_x..z (if any gyro), then accel_x..z (if any)
};

// The channels of samples [b, e) of `gyro` and `accel` (either may be empty), each analysed.
std::vector<AllanChannel> allan_channels(const std::vector<Vec3>& gyro, const std::vector<Vec3>& accel, std::size_t b,
                                         std::size_t e, double rate_hz);

Json allan_json(const AllanStudy& s);  // with the "kalibr" block
std::string kalibr_imu_yaml(const AllanStudy& s, const std::string& rostopic);
// A panel per sensor: the curves and the fitted lines.
void plot_allan(const AllanStudy& s, const std::filesystem::path& path, plot::FigureFormat format);
std::string allan_table(const AllanStudy& s);
// The notes and warnings for stderr ("" if none): B only a bound, K not seen.
std::string allan_notes(const AllanStudy& s);

}  // namespace otsimu::bench
