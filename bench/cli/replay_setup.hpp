#pragma once
// The part of `otsimu replay` that turns its command line into a recording and the settings it is
// replayed with: the recording's files, the calibration files, the sensors and filters, the
// start-up rest, the occlusion windows, the OTS noise and the faults. `otsimu twin` replays a real
// recording and its simulated twins with the very same settings, so both share this.
#include <string>

#include "bench/cli/cli_app.hpp"
#include "bench/report/replay_report.hpp"
#include "bench/scenario/scenario.hpp"
#include "bench/studies/replay.hpp"

namespace otsimu::cli {

// The options of the recording (--imu, --ots, --hdf5, ...) and of how it is replayed (--rest,
// --windows, --filter, --ots-rate, the motion calibration, the faults). Not --out or the figures.
// Without the --sensors option when `sensors_option` is false (twin: the scenario is the sensors).
void add_replay_options(CLI::App& c, bool sensors_option = true);

struct ReplayJob {
  bench::RecordingFiles files;
  bench::Recording recording;
  bench::ReplaySettings settings;     // windows placed, rest found, OTS noise chosen, faults set
  bench::ReplayCalibration calibration;
  bench::ReplaySources sources;
};

// Reads the recording and settles every setting, warning on stderr as `cmd` ("otsimu replay")
// where a default stands in for what was not given. `sensors`, when not null, is the sensors'
// and filters' scenario instead of --sensors; `default_files`, when not null, the recording read
// when no --hdf5, --imu or --ots is given. Throws UsageError (and the readers' errors) before
// anything is written.
ReplayJob prepare_replay(const Args& args, const std::string& cmd, const bench::Scenario* sensors = nullptr,
                         const bench::RecordingFiles* default_files = nullptr);

// bench::replay with its argument errors as UsageError.
bench::ReplayResult run_replay_job(const ReplayJob& job, const std::string& cmd);

}  // namespace otsimu::cli
