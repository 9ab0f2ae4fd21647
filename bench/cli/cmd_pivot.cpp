// otsimu pivot: tip (pivot) calibration of a tracked pointer from a pose recording.
#include <cstdio>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "bench/cli/cli_common.hpp"
#include "bench/io/json.hpp"
#include "bench/io/output_dir.hpp"
#include "bench/io/recording_io.hpp"
#include "fusion/characterisation/pivot.hpp"

namespace otsimu::cli {
namespace {

Json mm_json(const Vec3& v_m) { return Json(std::vector<double>{v_m.x() * 1e3, v_m.y() * 1e3, v_m.z() * 1e3}); }

std::string mm_text(const Vec3& v_m, int prec = 3) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "(%.*f, %.*f, %.*f)", prec, v_m.x() * 1e3, prec, v_m.y() * 1e3, prec, v_m.z() * 1e3);
  return buf;
}

}  // namespace

void add_pivot(CommandSet& cmds) {
  Command& c = cmds.add("pivot", "Pivot calibration: the instrument's tip offset from poses pivoting about it");
  c.description(
      "Solves [R_i  -I] [p_MT_M; p_OP_O] = -p_i by linear least squares over the poses of a marker swung\n"
      "about the instrument's tip (scikit-surgery's method): the tip offset in the marker frame and the\n"
      "pivot point in the OTS frame, with the RMS of all 3N residual components. Warns when the poses\n"
      "span too little rotation for the tip to be trusted. With --out, writes pivot.json and pivot.yaml\n"
      "(tip_offset_mm, for `otsimu replay --tip` or a replay calibration file's tip_offset_mm).");
  c.positional("FILE", "poses: 4x4 pose lines (default), a generic CSV (--columns) or otsimu's ots.csv");
  c.option("format", "NAME", "layout of FILE").choices({"poses", "csv", "otsimu"}).default_value("poses");
  c.option("columns", "SPEC", "column mapping for --format csv (grammar in scenarios/README.md)");
  c.option("min-spread-deg", "DEG", "warn below this rotation spread in the least observable direction")
      .number(0)
      .default_value("5");
  c.option("min-angle-deg", "DEG", "warn when no pose is further than this from the mean orientation")
      .number(0)
      .default_value("10");
  c.option("out", "DIR", "write pivot.json and pivot.yaml here").short_name('o');
  c.epilog("example:\n  otsimu pivot ../shared/data/pivot-poses/pivot_poses.txt --out out/pivot");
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

  std::ostringstream os;
  char buf[256];
  os << file << ": " << r.pose_count << " poses\n";
  os << "  tip offset in the marker frame  " << mm_text(r.p_MT_M) << " mm  (+- " << mm_text(r.sigma_p_MT_M) << ")\n";
  os << "  pivot point in the OTS frame    " << mm_text(r.p_OP_O) << " mm  (+- " << mm_text(r.sigma_p_OP_O) << ")\n";
  std::snprintf(buf, sizeof buf, "  RMS residual %.3f mm (3N components), largest |r_i| %.3f mm; tip length %.3f mm\n",
                r.rms_residual_m * 1e3, r.max_residual_m * 1e3, r.p_MT_M.norm() * 1e3);
  os << buf;
  std::snprintf(buf, sizeof buf, "  rotation spread %.2f / %.2f / %.2f deg (least %.2f), largest angle from the mean %.2f deg\n",
                r.rotation_spread_singular_values[0] * kDegPerRad, r.rotation_spread_singular_values[1] * kDegPerRad,
                r.rotation_spread_singular_values[2] * kDegPerRad, r.min_rotation_spread_rad * kDegPerRad,
                r.max_angle_from_mean_rad * kDegPerRad);
  os << buf;

  if (args.has("out")) {
    if (interrupted()) throw Interrupted{};  // Ctrl-C during the work: nothing written
    OutputDir out(args.get("out"));
    Json j = Json::object();
    j["file"] = file;
    j["poses"] = r.pose_count;
    j["tip_offset_mm"] = mm_json(r.p_MT_M);
    j["tip_offset_sigma_mm"] = mm_json(r.sigma_p_MT_M);
    j["pivot_point_mm"] = mm_json(r.p_OP_O);
    j["pivot_point_sigma_mm"] = mm_json(r.sigma_p_OP_O);
    j["rms_residual_mm"] = r.rms_residual_m * 1e3;
    j["max_residual_mm"] = r.max_residual_m * 1e3;
    j["rotation_spread_deg"] = Json(std::vector<double>{r.rotation_spread_singular_values[0] * kDegPerRad,
                                                                  r.rotation_spread_singular_values[1] * kDegPerRad,
                                                                  r.rotation_spread_singular_values[2] * kDegPerRad});
    j["max_angle_from_mean_deg"] = r.max_angle_from_mean_rad * kDegPerRad;
    j["rank"] = r.rank;
    j["rotation_spread_too_small"] = r.rotation_spread_too_small;
    write_text_file(out.file("pivot.json"), json_pretty(j) + "\n");
    // The same figures as YAML; `otsimu replay --tip pivot.yaml` reads tip_offset_mm.
    std::ostringstream y;
    y.precision(9);
    y << "# otsimu pivot " << file << "\n";
    y << "tip_offset_mm: [" << r.p_MT_M.x() * 1e3 << ", " << r.p_MT_M.y() * 1e3 << ", " << r.p_MT_M.z() * 1e3 << "]\n";
    y << "pivot_point_mm: [" << r.p_OP_O.x() * 1e3 << ", " << r.p_OP_O.y() * 1e3 << ", " << r.p_OP_O.z() * 1e3 << "]\n";
    y << "rms_residual_mm: " << r.rms_residual_m * 1e3 << "\n";
    y << "poses: " << r.pose_count << "\n";
    y << "rotation_spread_too_small: " << (r.rotation_spread_too_small ? "true" : "false") << "\n";
    write_text_file(out.file("pivot.yaml"), y.str());
    if (interrupted()) throw Interrupted{};  // the staged files are dropped
    out.commit();
  }
  std::cout << os.str();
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
