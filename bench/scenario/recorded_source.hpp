#pragma once
// The recording behind `motion.type: recorded` (scenarios/README.md, "Recorded motion"): read with
// the project's readers and fitted with the spline of sim/recorded_motion.hpp when the scenario
// is loaded, so that a bad file is a load error and every variant shares one fit.
#include <filesystem>

#include "bench/scenario/scenario.hpp"
#include "sim/recorded_motion.hpp"

namespace otsimu::bench {

// The recording's poses and its time origin t0, on its own clock.
struct RecordedPoses {
  sim::PoseSeries series;  // every frame read; lost ones are NaN (gaps)
  TimeNs t0_ns = 0;        // the recording's first sample, as `otsimu replay` takes it
};

// An HDF5 recording (bench/studies/replay.hpp read_recording: the optical frames the marker was
// seen in, t0 = the earliest IMU or optical stamp) or otsimu's truth.csv / ots.csv (told apart by
// the header; hidden ots.csv frames are gaps; t0 = the first row). Throws what the readers throw
// (their messages name the file).
RecordedPoses read_recorded_poses(const MotionSpec& motion, const std::filesystem::path& path);

// Reads `path` (already resolved), keeps the frames in [from_s, to_s] of it, fits the spline and
// fills motion.recorded, recorded_origin_ns (t0 + from_s), recorded_span_s (from from_s to the last
// frame kept) and recorded_path. Throws std::invalid_argument (or the readers' errors) when the
// file cannot be read, has too few frames, or the span is shorter than 1 s or longer than
// kMaxRunS.
void load_recorded_motion(MotionSpec& motion, const std::filesystem::path& path);

}  // namespace otsimu::bench
