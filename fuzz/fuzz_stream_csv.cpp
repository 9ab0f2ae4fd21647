// otsimu's own CSV files (sim/sensors/stream.hpp: parse_imu_csv, parse_ots_csv, parse_truth_csv),
// as `otsimu replay` reads a simulate output; the same input through all three. Documented
// errors: sensors::CsvError only. Contract checked: imu.csv and ots.csv round-trip exactly
// (format -> parse gives the same samples).
#include <cmath>
#include <cstring>

#include "fuzz/recording_checks.hpp"
#include "sim/sensors/stream.hpp"

namespace {

bool same(const otsimu::ImuSample& a, const otsimu::ImuSample& b) {
  return a.t_ns == b.t_ns && a.imu == b.imu && a.gyro_rad_s == b.gyro_rad_s && a.accel_m_s2 == b.accel_m_s2;
}
bool same(const otsimu::OtsSample& a, const otsimu::OtsSample& b) {
  return a.t_ns == b.t_ns && a.arrival_ns == b.arrival_ns && a.visible == b.visible &&
         a.spheres_seen == b.spheres_seen && a.q_OM.coeffs() == b.q_OM.coeffs() && a.p_OM_O == b.p_OM_O;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace otsimu;
  const std::string_view text = fuzz::as_text(data, size);
  try {
    const std::vector<ImuSample> s = sensors::parse_imu_csv(text, "imu.csv");
    std::vector<ImuSample> back;
    try {
      back = sensors::parse_imu_csv(sensors::format_imu_csv(s), "back");
    } catch (const sensors::CsvError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      fuzz::finding("format_imu_csv wrote what parse_imu_csv rejects");
    }
    if (back.size() != s.size()) fuzz::finding("imu.csv round trip changed the row count");
    for (std::size_t i = 0; i < s.size(); ++i)
      if (!same(s[i], back[i])) fuzz::finding("imu.csv round trip changed a sample");
  } catch (const sensors::CsvError&) {
  }
  try {
    const sensors::OtsCsv o = sensors::parse_ots_csv(text, "ots.csv");
    if (!o.reasons.empty() && o.reasons.size() != o.samples.size()) fuzz::finding("reasons not parallel to samples");
    sensors::OtsCsv back;
    try {
      back = sensors::parse_ots_csv(sensors::format_ots_csv(o.samples, o.reasons), "back");
    } catch (const sensors::CsvError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      fuzz::finding("format_ots_csv wrote what parse_ots_csv rejects");
    }
    if (back.samples.size() != o.samples.size() || back.reasons.size() != o.reasons.size())
      fuzz::finding("ots.csv round trip changed the row count");
    for (std::size_t i = 0; i < o.samples.size(); ++i)
      if (!same(o.samples[i], back.samples[i])) fuzz::finding("ots.csv round trip changed a sample");
    if (back.reasons != o.reasons) fuzz::finding("ots.csv round trip changed a reason");
  } catch (const sensors::CsvError&) {
  }
  try {
    const std::vector<TruthSample> t = sensors::parse_truth_csv(text, "truth.csv");
    (void)sensors::format_truth_csv(t);
  } catch (const sensors::CsvError&) {
  }
  return 0;
}
