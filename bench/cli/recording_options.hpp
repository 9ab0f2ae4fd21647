#pragma once
// The recording options `otsimu replay` and `otsimu characterise` share: the files (--hdf5 FILE
// [--hdf5-layout], or --imu / --ots with --format, --imu-columns, --ots-columns), the bad-row limit,
// --rest S|auto and --calibration, parsed into bench::RecordingFiles the same way for both.
#include <optional>
#include <string>
#include <string_view>

#include "bench/cli/cli_app.hpp"
#include "bench/studies/replay.hpp"

namespace otsimu::cli {

// Adds the options (with_truth: also --truth and --truth-columns, which replay reads).
void add_recording_options(CLI::App& c, bool with_truth);
// The files the options name, and what each column mapping applies to. UsageError (naming
// `command`) for a combination that cannot be read: --hdf5 with --imu, a mapping its format ignores, ...
bench::RecordingFiles recording_files(const Args& args, const std::string& command, bool with_truth);
// "" or why `v` is not a --rest value (seconds >= 0 or auto).
std::string rest_problem(std::string_view v);
// --rest: nullopt for auto or absent (then `given` is false).
std::optional<double> rest_seconds(const Args& args, bool& given);
// The read reports' skipped rows on stderr.
void report_skipped_rows(const bench::Recording& rec, const std::string& command);

}  // namespace otsimu::cli
