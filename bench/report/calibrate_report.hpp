#pragma once
// The outputs of `otsimu calibrate`: calibration.json and the text on stdout, for a user's
// recording (Eq. 1, the ellipsoid, the gyro bias at rest) and for a simulated scenario run.
#include <cstdint>
#include <optional>
#include <string>

#include "bench/io/json.hpp"
#include "bench/report/report.hpp"
#include "fusion/calibration/accel_fit.hpp"
#include "fusion/calibration/static_detection.hpp"

namespace otsimu::bench {

// What `otsimu calibrate --accel FILE` found.
struct RecordingCalibration {
  std::string accel_file;  // as given
  calib::StaticDetectorOptions detector;
  std::size_t static_intervals = 0;
  calib::SphereFit sphere;                   // Eq. (1)
  std::optional<calib::EllipsoidFit> ellipsoid;  // --model ellipsoid
  std::optional<calib::GyroBias> gyro_bias;      // --gyro
};

Json recording_calibration_json(const RecordingCalibration& c);
std::string recording_calibration_text(const RecordingCalibration& c);

// calibration_json(r) with the estimate of run `run` (r.runs.front()).
Json scenario_calibration_json(const CalibrationVariantResult& r, std::uint64_t run);

}  // namespace otsimu::bench
