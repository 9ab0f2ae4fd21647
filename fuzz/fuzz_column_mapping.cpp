// The column-mapping spec (bench/io/recording_io.hpp: ColumnMapping::parse, `--imu-columns` /
// `--ots-columns`). Documented errors: std::invalid_argument only. Contract checked:
// parse(to_spec()) == the mapping, and to_spec() is a fixed point.
#include <stdexcept>

#include "bench/io/recording_io.hpp"
#include "fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace otsimu;
  recording::ColumnMapping m;
  try {
    m = recording::ColumnMapping::parse(fuzz::as_text(data, size));
  } catch (const std::invalid_argument&) {
    return 0;
  }
  const std::string spec = m.to_spec();
  recording::ColumnMapping back;
  try {
    back = recording::ColumnMapping::parse(spec);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::finding("to_spec() wrote a spec parse() rejects");
  }
  if (!(back == m)) fuzz::finding("parse(to_spec()) != mapping");
  if (back.to_spec() != spec) fuzz::finding("to_spec() is not a fixed point");
  return 0;
}
