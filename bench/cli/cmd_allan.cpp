// otsimu allan: noise characterisation of an IMU recording by the overlapping Allan deviation, and
// a Kalibr imu.yaml that a scenario (`imu2: {kalibr: imu.yaml}`) or `otsimu replay --imu-params`
// can use.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <iostream>

#include "bench/cli/cli_common.hpp"
#include "bench/io/json.hpp"
#include "bench/io/output_dir.hpp"
#include "bench/report/allan_report.hpp"
#include "bench/io/recording_io.hpp"

namespace otsimu::cli {
namespace {

std::optional<std::pair<double, double>> parse_range(std::string_view text) {
  const std::size_t c = text.find(':');
  if (c == std::string_view::npos) return std::nullopt;
  double a = 0, b = 0;
  const auto ra = std::from_chars(text.data(), text.data() + c, a);
  const auto rb = std::from_chars(text.data() + c + 1, text.data() + text.size(), b);
  if (ra.ec != std::errc() || ra.ptr != text.data() + c || rb.ec != std::errc() ||
      rb.ptr != text.data() + text.size() || !(a >= 0) || !(b > a))
    return std::nullopt;
  return std::make_pair(a, b);
}

std::string range_problem(std::string_view v) {
  return parse_range(v) ? "" : "expects START:END in seconds from the first sample, 0 <= START < END";
}

}  // namespace

void add_allan(Cli& cmds) {
  CLI::App& c = cmds.add("allan", "IMU noise characterisation (overlapping Allan deviation) and a Kalibr imu.yaml", run_allan);
  c.description("Computes the overlapping Allan deviation of each gyro and accelerometer axis on a log grid of\n"
      "tau (10 per decade, up to a quarter of the record), fits the white-noise density N (the slope\n"
      "-1/2 line, read at tau = 1 s) and the rate random walk K (slope +1/2, read at tau = 3 s), and\n"
      "takes the bias instability as the curve's minimum / 0.664. Record a still IMU for hours for K.\n"
      "Writes allan.json (curves and figures per axis), allan.png (log-log, fitted lines; --figures) and imu.yaml\n"
      "(Kalibr's keys, the largest axis of each sensor) into --out.");
  positionals(c, "FILE", "otsimu imu.csv (default), a generic CSV (--columns) or `t x y z` text (--text)", 1, 1);
  c.add_option("--rate", "sample rate (tau0 = 1 / rate)")->type_name("HZ")->required()->check(number(0, 1e6, true));
  c.add_option("--columns", "column mapping of a generic CSV with gyro and accel (scenarios/README.md)")->type_name("SPEC");
  c.add_option("--sensor", "which IMU of an otsimu imu.csv")->type_name("ID")->check(choices({"I1", "I2"}))->default_str("I2");
  c.add_option("--text", "FILE is `t x y z` text of one sensor")->type_name("KIND")->check(choices({"gyro", "accel"}));
  c.add_option("--scale", "--text values per SI unit (raw counts per rad/s or per m/s^2)")->type_name("K")->check(number(0, 1e12, true))->default_str("1");
  c.add_option("--range", "use only the samples in this time range [s from the first]")->type_name("START:END")->check(check(range_problem));
  c.add_option("--rostopic", "rostopic written into imu.yaml")->type_name("TOPIC")->default_str("/imu0");
  c.add_option("-o,--out", "output folder")->type_name("DIR")->required();
  add_figures_option(c);
  c.footer("examples:\n  otsimu allan still/imu.csv --rate 100 --out out/allan\n"
           "  otsimu allan ../shared/data/xsens-multipose/xsens_gyro.txt --text gyro --scale 4778 \\\n"
           "      --range 0:50 --rate 100 --out out/xsens-allan");
}

int run_allan(const Args& args) {
  const std::string file = args.get("FILE");
  const double rate_hz = args.get_double("rate");
  std::vector<TimeNs> t;
  std::vector<Vec3> gyro, accel;
  std::vector<recording::ReadReport> reports;
  if (args.has("text")) {
    if (args.has("columns")) throw UsageError("otsimu allan: give --text or --columns, not both");
    const recording::ImuTextSeries s = recording::read_imu_text(file);
    const double k = args.get_double("scale");
    t = s.t_ns;
    for (const Vec3& v : s.values) (args.get("text") == "gyro" ? gyro : accel).push_back(v / k);
    reports.push_back(s.report);
  } else {
    const recording::ColumnMapping m = recording::ColumnMapping::parse(
        args.has("columns") ? args.get("columns")
                            : "time=t_ns:ns,gyro=gyro_x,gyro_y,gyro_z:rad/s,accel=accel_x,accel_y,accel_z:m/s2,select=sensor:" +
                                  args.get("sensor"));
    const recording::ImuRecording r = recording::read_imu_csv(file, m, ImuId::I2);
    for (const ImuSample& x : r.samples) {
      t.push_back(x.t_ns);
      gyro.push_back(x.gyro_rad_s);
      accel.push_back(x.accel_m_s2);
    }
    reports.push_back(r.report);
  }
  for (const auto& r : reports)
    if (r.skipped_rows() > 0)
      std::cerr << "otsimu allan: " << file << ": skipped " << r.skipped_rows() << " of " << r.data_rows << " rows:\n"
                << r.summary() << "\n";
  // The time range, then a check that the stamps are as regular as --rate says (Allan variance
  // assumes uniform sampling; skipped rows leave gaps the analysis cannot see).
  std::size_t b = 0, e = t.size();
  if (args.has("range")) {
    const auto [a_s, b_s] = *parse_range(args.get("range"));
    const TimeNs t0 = t.front();
    b = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), t0 + s_to_ns(a_s)) - t.begin());
    e = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), t0 + s_to_ns(b_s)) - t.begin());
  }
  if (e - b < 100)
    throw std::invalid_argument("otsimu allan: " + file + ": only " + std::to_string(e - b) +
                                " samples in range; the Allan deviation needs a long still record");
  const double duration_s = ns_to_s(t[e - 1] - t[b]);
  const double rate_from_stamps = static_cast<double>(e - b - 1) / duration_s;
  if (std::abs(rate_from_stamps / rate_hz - 1.0) > 0.01)
    std::cerr << "otsimu allan: warning: the stamps give " << rate_from_stamps << " Hz on average, --rate says "
              << rate_hz << " Hz; tau is computed from --rate\n";

  bench::AllanStudy study;
  study.file = file;
  study.rate_hz = rate_hz;
  study.samples = e - b;
  study.duration_s = duration_s;
  study.channels = bench::allan_channels(gyro, accel, b, e, rate_hz);

  if (interrupted()) throw Interrupted{};  // Ctrl-C during the work: nothing written
  OutputDir out(args.get("out"));
  write_text_file(out.file("allan.json"), json_pretty(bench::allan_json(study)) + "\n");
  write_text_file(out.file("imu.yaml"), bench::kalibr_imu_yaml(study, args.get("rostopic")));
  const plot::FigureFormat figures = figures_format(args);
  bench::plot_allan(study, out.file("allan" + plot::figure_extension(figures)), figures);
  if (interrupted()) throw Interrupted{};  // the staged files are dropped
  out.commit();

  std::cout << bench::allan_table(study);
  std::cerr << bench::allan_notes(study);
  std::cerr << "wrote allan.json, allan" << plot::figure_extension(figures) << ", imu.yaml to " << out.out().string() << "\n";
  return kExitOk;
}

}  // namespace otsimu::cli
