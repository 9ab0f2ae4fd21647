#pragma once
// The outputs of `otsimu replay` (bench/studies/replay.hpp): summary.json in bench's shape with a
// "replay" block, and the lines after the table on stdout.
#include <string>

#include "bench/io/json.hpp"
#include "bench/studies/replay.hpp"
#include "bench/studies/replay_calibration.hpp"

namespace otsimu::bench {

// Where the replay's settings came from, as the user is told.
struct ReplaySources {
  std::string file;        // summary.json's scenario "file": the OTS or HDF5 file
  std::string ots_noise;   // "--ots-noise-deg", "estimated from the visible motion (...)", ...
  std::string rest;        // "--rest", "found in the data (...)", ...
  std::string movement;    // what placed the --windows ("" without --windows)
};

Json replay_summary_json(const Recording& rec, const ReplaySettings& set, const ReplayResult& result,
                         const ReplayCalibration& cal, const ReplaySources& sources);
// After the table: the reference, the withheld frames and their windows, the rest, the OTS noise,
// the faults and the health block.
std::string replay_text(const Recording& rec, const ReplaySettings& set, const ReplayResult& result,
                        const ReplaySources& sources);

}  // namespace otsimu::bench
