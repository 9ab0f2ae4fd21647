// Generic CSV recordings with a column mapping (bench/io/recording_io.hpp: read_ots_csv,
// read_imu_csv). Input: the mapping spec on the first line, the file after it. Documented
// errors: std::invalid_argument (the spec, or a mapping the reader cannot use) and
// recording::RecordingError (the file).
#include <sstream>
#include <stdexcept>

#include "bench/io/recording_io.hpp"
#include "fuzz/recording_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace otsimu;
  const std::string_view text = fuzz::as_text(data, size);
  const std::size_t nl = text.find('\n');
  if (nl == std::string_view::npos) return 0;
  recording::ColumnMapping m;
  try {
    m = recording::ColumnMapping::parse(text.substr(0, nl));
  } catch (const std::invalid_argument&) {
    return 0;
  }
  const std::string body(text.substr(nl + 1));
  try {
    std::istringstream in(body);
    const recording::OtsRecording r = recording::read_ots_csv(in, "ots.csv", m);
    fuzz::check_ots(r.samples);
    fuzz::check_report(r.report, r.samples.size());
  } catch (const std::invalid_argument&) {
  } catch (const recording::RecordingError&) {
  }
  try {
    std::istringstream in(body);
    const recording::ImuRecording r = recording::read_imu_csv(in, "imu.csv", m, ImuId::I2);
    fuzz::check_imu(r.samples);
    fuzz::check_report(r.report, r.samples.size());
  } catch (const std::invalid_argument&) {
  } catch (const recording::RecordingError&) {
  }
  return 0;
}
