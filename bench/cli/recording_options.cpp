#include "bench/cli/recording_options.hpp"

#include <charconv>
#include <cmath>
#include <iostream>

#include "bench/io/hdf5_recording.hpp"

namespace otsimu::cli {

void add_recording_options(CLI::App& c, bool with_truth) {
  c.add_option("--imu", "IMU file: otsimu imu.csv (both IMUs), or IMU2 as CSV with --imu-columns")->type_name("FILE");
  c.add_option("--imu1", "IMU1 (on the OTS) as CSV with the same --imu-columns")->type_name("FILE");
  c.add_option("--ots", "OTS poses of the marker, in --format")->type_name("FILE");
  c.add_option("--hdf5", "instead of --imu/--ots: one HDF5 file with both streams (e.g. a BROAD trial)")->type_name("FILE");
  c.add_option("--hdf5-layout", "its dataset names: 'broad', or gyro=D,accel=D,quat=D[:xyzw],pos=D,movement=D,rate=ATTR")->type_name("SPEC")->default_str("broad");
  if (with_truth) c.add_option("--truth", "independent reference orientation, in --format (otsimu: truth.csv)")->type_name("FILE");
  CLI::Option* format = with_truth ? c.add_option("--format", "layout of --ots and --truth") : c.add_option("--format", "layout of --ots");
  format->type_name("NAME")->check(choices({"otsimu", "csv", "poses"}))->default_str("otsimu");
  c.add_option("--imu-columns", "column mapping of a generic IMU CSV (grammar in scenarios/README.md)")->type_name("SPEC");
  c.add_option("--ots-columns", "column mapping of a generic OTS CSV (--format csv)")->type_name("SPEC");
  if (with_truth) c.add_option("--truth-columns", "column mapping of a generic truth CSV (default: --ots-columns)")->type_name("SPEC");
  c.add_option("--calibration", "R_MI2, R_OI1, accelerometer biases, tip, rest (YAML; or calibrate's calibration.json)")->type_name("FILE");
  c.add_option("--rest", "start-up rest from the recording's start [s], or auto: the still start found from the data")->type_name("S|auto")->check(check(rest_problem));
  c.add_option("--max-bad-fraction", "reject a file when more of its rows than this are bad")->type_name("F")->check(number(0, 1))->default_str("0.5");
}

std::string rest_problem(std::string_view v) {
  double x = 0;
  const auto r = std::from_chars(v.data(), v.data() + v.size(), x);
  const bool number_ok = !v.empty() && r.ec == std::errc() && r.ptr == v.data() + v.size() && std::isfinite(x) && x >= 0;
  return v == "auto" || number_ok ? "" : "expects seconds >= 0 or 'auto'";
}

std::optional<double> rest_seconds(const Args& args, bool& given) {
  given = args.has("rest");
  if (!given || args.get("rest") == "auto") return std::nullopt;
  return std::stod(args.get("rest"));
}

bench::RecordingFiles recording_files(const Args& args, const std::string& command, bool with_truth) {
  const std::string who = "otsimu " + command + ": ";
  bench::RecordingFiles files;
  files.read.max_bad_fraction = args.get_double("max-bad-fraction");
  // Keys of add_recording_options; --truth and --truth-columns only where declared (replay).
  const auto has = [&](const char* key) {
    const std::string_view k(key);
    if ((k == "truth" || k == "truth-columns") && !with_truth) return false;
    return args.has(key);
  };
  if (has("hdf5")) {
    for (const char* key : {"imu", "ots", "imu1", "truth", "imu-columns", "ots-columns", "truth-columns", "format"})
      if (has(key)) throw UsageError(who + "--hdf5 holds both streams: --" + key + " cannot go with it");
    files.hdf5 = args.get("hdf5");
    files.hdf5_layout = args.get("hdf5-layout");
    recording::Hdf5Layout::parse(files.hdf5_layout);  // a bad layout before anything is read
    return files;
  }
  if (has("hdf5-layout")) throw UsageError(who + "--hdf5-layout describes --hdf5 FILE, which is not given");
  if (!has("imu") || !has("ots")) throw UsageError(who + "give the recording as --imu FILE and --ots FILE, or as --hdf5 FILE");
  files.imu = args.get("imu");
  if (has("imu-columns")) files.imu_columns = recording::ColumnMapping::parse(args.get("imu-columns"));
  if (has("imu1")) {
    if (!files.imu_columns) throw UsageError(who + "--imu1 needs --imu-columns (otsimu's imu.csv holds both IMUs)");
    files.imu1 = args.get("imu1");
  }
  files.ots = args.get("ots");
  const std::string format = args.get("format");
  files.ots_format = format == "csv"     ? bench::PoseFileFormat::kCsv
                     : format == "poses" ? bench::PoseFileFormat::kPoses
                                         : bench::PoseFileFormat::kOtsimu;
  // A mapping that the chosen format would ignore is an error, not a silent default.
  for (const char* key : {"ots-columns", "truth-columns"})
    if (has(key) && files.ots_format != bench::PoseFileFormat::kCsv)
      throw UsageError(who + "--" + key + " describes a generic CSV: it needs --format csv (now --format " + format + ")");
  if (has("ots-columns")) files.ots_columns = recording::ColumnMapping::parse(args.get("ots-columns"));
  if (has("truth-columns")) files.truth_columns = recording::ColumnMapping::parse(args.get("truth-columns"));
  if (files.ots_format == bench::PoseFileFormat::kCsv && !files.ots_columns)
    throw UsageError(who + "--format csv needs --ots-columns SPEC");
  if (has("truth")) files.truth = args.get("truth");
  return files;
}

void report_skipped_rows(const bench::Recording& rec, const std::string& command) {
  for (const recording::ReadReport& r : rec.reports) {
    if (r.skipped_rows() == 0) continue;
    std::string s = r.summary();
    for (std::size_t p = s.find('\n'); p != std::string::npos; p = s.find('\n', p + 3)) s.replace(p, 1, "\n  ");
    std::cerr << "otsimu " << command << ": " << r.source << ": skipped " << r.skipped_rows() << " of " << r.data_rows
              << " rows:\n  " << s << "\n";
  }
}

}  // namespace otsimu::cli
