// The fuzz build's loaders stop short of reading a recorded motion's file: load_recorded_motion
// (bench/scenario/recorded_source.cpp) reads it through replay's recording reader, which pulls in
// the filters and the whole replay. Here it fails like an unreadable file would, so the scenario
// harness still reaches every check of the motion keys up to the read; the readers it would call
// have harnesses of their own (fuzz_hdf5_recording, fuzz_recording_csv, fuzz_stream_csv).
#include <stdexcept>

#include "bench/scenario/recorded_source.hpp"

namespace otsimu::bench {

void load_recorded_motion(MotionSpec&, const std::filesystem::path& path) {
  throw std::runtime_error("cannot read '" + path.string() + "' in the fuzz build (recorded motions are not fuzzed here)");
}

}  // namespace otsimu::bench
