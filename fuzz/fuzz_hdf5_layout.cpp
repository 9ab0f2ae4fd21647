// The HDF5 layout spec (bench/io/hdf5_recording.hpp: Hdf5Layout::parse, `replay --hdf5-layout`).
// Documented errors: std::invalid_argument only. Contract checked: parse(to_spec()) == layout.
#include <stdexcept>

#include "bench/io/hdf5_recording.hpp"
#include "fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace otsimu;
  recording::Hdf5Layout l;
  try {
    l = recording::Hdf5Layout::parse(fuzz::as_text(data, size));
  } catch (const std::invalid_argument&) {
    return 0;
  }
  const std::string spec = l.to_spec();
  recording::Hdf5Layout back;
  try {
    back = recording::Hdf5Layout::parse(spec);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::finding("to_spec() wrote a spec parse() rejects");
  }
  if (!(back == l)) fuzz::finding("parse(to_spec()) != layout");
  return 0;
}
