// otsimu pivot: tip (pivot) calibration of a tracked pointer from a pose recording.
#include <iostream>
#include <stdexcept>
#include <string>

#include "bench/cli/cli_common.hpp"
#include "bench/io/json.hpp"
#include "bench/io/output_dir.hpp"
#include "bench/io/recording_io.hpp"
#include "bench/report/pivot_report.hpp"
#include "fusion/characterisation/pivot.hpp"

namespace otsimu::cli {

void add_pivot(Cli& cmds) {
  CLI::App& c = cmds.add("pivot", "Pivot calibration: the instrument's tip offset from poses pivoting about it", run_pivot);
  c.description("Solves [R_i  -I] [p_MT_M; p_OP_O] = -p_i by linear least squares over the poses of a marker swung\n"
      "about the instrument's tip (scikit-surgery's method): the tip offset in the marker frame and the\n"
      "pivot point in the OTS frame, with the RMS of all 3N residual components. Warns when the poses\n"
      "span too little rotation for the tip to be trusted. With --out, writes pivot.json and pivot.yaml\n"
      "(tip_offset_mm, for `otsimu replay --tip` or a replay calibration file's tip_offset_mm).");
  positionals(c, "FILE", "poses: 4x4 pose lines (default), a generic CSV (--columns) or otsimu's ots.csv", 1, 1);
  c.add_option("--format", "layout of FILE")->type_name("NAME")->check(choices({"poses", "csv", "otsimu"}))->default_str("poses");
  c.add_option("--columns", "column mapping for --format csv (grammar in scenarios/README.md)")->type_name("SPEC");
  c.add_option("--min-spread-deg", "warn below this rotation spread in the least observable direction")->type_name("DEG")->check(number(0))->default_str("5");
  c.add_option("--min-angle-deg", "warn when no pose is further than this from the mean orientation")->type_name("DEG")->check(number(0))->default_str("10");
  c.add_option("-o,--out", "write pivot.json and pivot.yaml here")->type_name("DIR");
  c.footer("example:\n  otsimu pivot ../shared/data/pivot-poses/pivot_poses.txt --out out/pivot");
}

int run_pivot(const Args& args) {
  const std::string file = args.get("FILE");
  const std::string format = args.get("format");
  recording::OtsRecording rec;
  if (format == "poses") {
    rec = recording::read_pose_lines(file);
  } else if (format == "csv") {
    if (!args.has("columns")) throw UsageError("otsimu pivot: --format csv needs --columns SPEC");
    rec = recording::read_ots_csv(file, recording::ColumnMapping::parse(args.get("columns")));
  } else {
    rec = recording::read_ots_csv(file, recording::ColumnMapping::parse(
                                            "time=t_ns:ns,visible=visible,quat=qw,qx,qy,qz:wxyz,pos=px,py,pz:m"));
  }
  if (rec.report.skipped_rows() > 0)
    std::cerr << "otsimu pivot: " << file << ": skipped " << rec.report.skipped_rows() << " of "
              << rec.report.data_rows << " rows:\n" << rec.report.summary() << "\n";
  characterisation::PivotOptions po;
  po.min_rotation_spread_rad = args.get_double("min-spread-deg") * kRadPerDeg;
  po.min_max_angle_rad = args.get_double("min-angle-deg") * kRadPerDeg;
  const characterisation::PivotResult r = characterisation::pivot_calibrate(rec.samples, po);
  // A rank-deficient set has no unique tip: its "+- 0.000 mm" would be the pseudo-inverse's, not
  // an uncertainty. An error, not a figure.
  if (r.rank < 6)
    throw std::invalid_argument(file + ": the " + std::to_string(r.pose_count) + " poses determine only " +
                                std::to_string(r.rank) + " of the 6 unknowns (tip offset and pivot point): " +
                                "they rotate too little (or about one axis only); swing the instrument about "
                                "its tip in two directions");

  const std::string text = bench::pivot_text(file, r);

  if (args.has("out")) {
    if (interrupted()) throw Interrupted{};  // Ctrl-C during the work: nothing written
    OutputDir out(args.get("out"));
    write_text_file(out.file("pivot.json"), json_pretty(bench::pivot_json(file, r)) + "\n");
    // The same figures as YAML; `otsimu replay --tip pivot.yaml` reads tip_offset_mm.
    write_text_file(out.file("pivot.yaml"), bench::pivot_yaml(file, r));
    if (interrupted()) throw Interrupted{};  // the staged files are dropped
    out.commit();
  }
  std::cout << text;
  if (r.rotation_spread_too_small) {
    std::cerr << "otsimu pivot: warning: the poses span too little rotation to trust the tip:";
    if (r.spread_direction_too_small)
      std::cerr << " least spread " << r.min_rotation_spread_rad * kDegPerRad << " deg < " << args.get("min-spread-deg")
                << " deg (rotations nearly about one axis?)";
    if (r.max_angle_too_small)
      std::cerr << " largest angle from the mean " << r.max_angle_from_mean_rad * kDegPerRad << " deg < "
                << args.get("min-angle-deg") << " deg";
    std::cerr << "; swing the instrument further about its tip in two directions\n";
  }
  return kExitOk;
}

}  // namespace otsimu::cli
