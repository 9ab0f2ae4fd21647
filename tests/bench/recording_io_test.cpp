#include "bench/io/recording_io.hpp"

#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include "fusion/characterisation/pivot.hpp"

using namespace otsimu;
using namespace otsimu::recording;

namespace {

const std::string kPivotFile = std::string(OTSIMU_SHARED_DATA_DIR) + "/pivot-poses/pivot_poses.txt";
const std::string kXsensAcc = std::string(OTSIMU_SHARED_DATA_DIR) + "/xsens-multipose/xsens_acc.txt";
const std::string kXsensGyro = std::string(OTSIMU_SHARED_DATA_DIR) + "/xsens-multipose/xsens_gyro.txt";

// Builds a text file line by line and remembers which line each labelled row landed on.
struct Text {
  std::ostringstream out;
  std::size_t line = 0;
  std::size_t add(const std::string& s) {
    out << s << "\n";
    return ++line;
  }
  std::string str() const { return out.str(); }
};

// A pose line for rotation Rz(angle) scaled by `scale`, translation (x, 2x, 3x) mm.
std::string pose_line(const std::string& t, double angle, double x_mm, double scale = 1.0,
                      const std::string& bottom = "0 0 0 1") {
  const Mat3 R = Eigen::AngleAxisd(angle, Vec3::UnitZ()).toRotationMatrix() * scale;
  std::ostringstream s;
  s << std::setprecision(12) << t;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) s << " " << R(r, c);
    s << " " << x_mm * (r + 1);
  }
  s << " " << bottom;
  return s.str();
}

// Exact decimal rendering of t_ns in a coarser unit (no double round trip).
std::string ns_in(TimeNs t, TimeNs per_unit, int digits) {
  std::ostringstream s;
  s << t / per_unit << "." << std::setw(digits) << std::setfill('0') << t % per_unit;
  return s.str();
}

void check_same_poses(const std::vector<OtsSample>& a, const std::vector<OtsSample>& b) {
  REQUIRE(a.size() == b.size());
  double max_angle = 0, max_dp = 0;
  bool same_t = true;
  for (std::size_t i = 0; i < a.size(); ++i) {
    same_t = same_t && a[i].t_ns == b[i].t_ns && a[i].visible == b[i].visible;
    max_angle = std::max(max_angle, a[i].q_OM.angularDistance(b[i].q_OM));
    max_dp = std::max(max_dp, (a[i].p_OM_O - b[i].p_OM_O).norm());
  }
  CHECK(same_t);
  // 17 significant digits round-trip doubles; what is left is the unit scaling's rounding.
  CHECK(max_angle < 1e-12);
  CHECK(max_dp < 1e-12);
}

}  // namespace

TEST_CASE("recording: the pivot file reads 1151 poses at a 45 ms median spacing", "[recording]") {
  const OtsRecording rec = read_pose_lines(kPivotFile);
  const ReadReport& r = rec.report;
  CHECK(rec.samples.size() == 1151);
  CHECK(r.lines == 1153);  // two comment lines
  CHECK(r.data_rows == 1151);
  CHECK(r.accepted_rows == 1151);
  CHECK(r.skipped_rows() == 0);
  // README: "Median spacing 45 ms" (a ~22 Hz tracker).
  CHECK(static_cast<double>(r.median_spacing_ns) * 1e-6 == Approx(45.0).margin(1.0));
  CHECK(r.min_spacing_ns > 0);
  CHECK(r.max_spacing_ns >= r.median_spacing_ns);
  // First line, read exactly: ns timestamp as an integer, translation mm -> m.
  const OtsSample& s0 = rec.samples.front();
  CHECK(s0.t_ns == 1378476416922755200LL);
  CHECK(s0.arrival_ns == s0.t_ns);
  CHECK(s0.visible);
  CHECK(s0.p_OM_O.x() == Approx(-0.4255186462402).epsilon(1e-14));
  CHECK(s0.p_OM_O.z() == Approx(-2.0179345703125).epsilon(1e-14));
  Mat3 R0;
  R0 << 0.2324886024, -0.9449805021, 0.2301324457, -0.9594704509, -0.1840910465, 0.2133705467,
      -0.1592656821, -0.2704114914, -0.9494799376;
  // The tracker's matrices are orthonormal to ~1e-7 (single-precision maths, printed to 10
  // digits); the stored rotation is the polar factor R0 (R0^T R0)^-1/2 ~ R0 (I - E/2) with
  // E = R0^T R0 - I, so it moves each entry by about half the defect: below the defect itself.
  const double defect0 = (R0.transpose() * R0 - Mat3::Identity()).cwiseAbs().maxCoeff();
  INFO("defect of the first matrix " << defect0 << ", max over the file " << r.max_rotation_defect);
  CHECK((s0.q_OM.toRotationMatrix() - R0).cwiseAbs().maxCoeff() < defect0);
  CHECK(r.max_rotation_defect >= defect0);
  CHECK(r.max_rotation_defect < ReadOptions{}.normalise_note_tolerance);
  CHECK(r.rotations_normalised.count == 0);
  for (std::size_t i = 1; i < rec.samples.size(); ++i) REQUIRE(rec.samples[i].t_ns > rec.samples[i - 1].t_ns);
}

TEST_CASE("recording: pivot calibration on the read poses gives the published figures", "[recording]") {
  const OtsRecording rec = read_pose_lines(kPivotFile);
  const auto r = characterisation::pivot_calibrate(std::span<const OtsSample>(rec.samples));
  // Same figures as the fusion test on the raw matrices: the projection onto SO(3) moves the
  // rotations by ~1e-9, i.e. ~1e-6 mm at 0.4 m.
  CHECK(r.p_MT_M.x() * 1e3 == Approx(-14.476).margin(5e-4));
  CHECK(r.p_MT_M.y() * 1e3 == Approx(395.143).margin(5e-4));
  CHECK(r.p_MT_M.z() * 1e3 == Approx(-7.558).margin(5e-4));
  CHECK(r.p_OP_O.x() * 1e3 == Approx(-805.285).margin(5e-4));
  CHECK(r.p_OP_O.y() * 1e3 == Approx(-85.448).margin(5e-4));
  CHECK(r.p_OP_O.z() * 1e3 == Approx(-2112.066).margin(5e-4));
  CHECK(r.rms_residual_m * 1e3 == Approx(1.838).margin(5e-4));
}

TEST_CASE("recording: the generic reader with a whitespace matrix mapping reads the pivot file alike",
          "[recording]") {
  const auto m = ColumnMapping::parse(
      "delim=whitespace,time=#0:ns,rot=#1,#2,#3,#5,#6,#7,#9,#10,#11,pos=#4,#8,#12:mm");
  CHECK_FALSE(m.has_header);
  const OtsRecording generic = read_ots_csv(kPivotFile, m);
  const OtsRecording lines = read_pose_lines(kPivotFile);
  check_same_poses(generic.samples, lines.samples);
  CHECK(generic.report.data_rows == 1151);
}

TEST_CASE("recording: each kind of bad pose line is skipped and counted with its line", "[recording]") {
  Text t;
  t.add("# comment");
  t.add(pose_line("1000", 0.1, 10));
  t.add(pose_line("2000", 0.2, 11));
  const std::size_t l_count = t.add("3000 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0");  // 16 fields
  t.add(pose_line("3000", 0.3, 12));
  std::string unparsable = pose_line("4000", 0.4, 13);
  unparsable[unparsable.find(' ') + 1] = 'x';  // "x.9210..." in r00
  const std::size_t l_unparsable = t.add(unparsable);
  const std::size_t l_nan = t.add(pose_line("4000", 0.4, std::nan("")));
  const std::size_t l_rot = t.add(pose_line("4000", 0.4, 13, 1.01));  // |R^T R - I| = 0.02
  const std::size_t l_bottom = t.add(pose_line("4000", 0.4, 13, 1.0, "0 0 1 1"));
  t.add("");  // blank lines are neither data nor errors
  t.add(pose_line("4000", 0.4, 13));
  const std::size_t l_back = t.add(pose_line("3500", 0.5, 14));
  const std::size_t l_dup = t.add(pose_line("4000", 0.5, 14));
  for (int k = 0; k < 8; ++k) t.add(pose_line(std::to_string(5000 + 1000 * k), 0.6 + 0.1 * k, 15 + k));

  std::istringstream in(t.str());
  const OtsRecording rec = read_pose_lines(in, "bad.txt");
  const ReadReport& r = rec.report;
  // 12 good rows, 7 bad: 7 / 19 = 37 % < 50 %, so the file is kept.
  CHECK(r.data_rows == 19);
  CHECK(r.accepted_rows == 12);
  CHECK(rec.samples.size() == 12);
  CHECK(r.skipped_rows() == 7);
  const auto one_at = [&](RowIssue k, std::size_t line) {
    INFO(to_string(k));
    CHECK(r.issue(k).count == 1);
    CHECK(r.issue(k).first_lines == std::vector<std::size_t>{line});
  };
  one_at(RowIssue::wrong_column_count, l_count);
  one_at(RowIssue::unparsable_number, l_unparsable);
  one_at(RowIssue::non_finite, l_nan);
  one_at(RowIssue::non_unit_rotation, l_rot);
  one_at(RowIssue::bad_homogeneous_row, l_bottom);
  one_at(RowIssue::time_backwards, l_back);
  one_at(RowIssue::duplicate_timestamp, l_dup);
  // The summary names every kind with its line.
  const std::string s = r.summary();
  CHECK_THAT(s, Catch::Contains("time_backwards: 1 (line " + std::to_string(l_back) + ")"));
  CHECK_THAT(s, Catch::Contains("non_unit_rotation: 1 (line " + std::to_string(l_rot) + ")"));
  // Accepted rows are the good ones, in order, untouched.
  CHECK(rec.samples[3].t_ns == 4000);
  CHECK(rec.samples[3].p_OM_O.y() == Approx(0.026));
}

TEST_CASE("recording: a file dominated by bad rows is rejected with its line numbers", "[recording]") {
  SECTION("more than half bad") {
    Text t;
    for (int k = 0; k < 4; ++k) t.add(pose_line(std::to_string(1000 * (k + 1)), 0.1 * k, 10));
    std::vector<std::size_t> nan_lines;
    for (int k = 0; k < 5; ++k) nan_lines.push_back(t.add(pose_line(std::to_string(9000 + k), 0.1, std::nan(""))));
    std::istringstream in(t.str());
    try {
      read_pose_lines(in, "mostly_bad.txt");
      FAIL("a file with 5 of 9 rows bad must be rejected");
    } catch (const RecordingError& e) {
      const std::string w = e.what();
      CHECK_THAT(w, Catch::Contains("mostly_bad.txt"));
      CHECK_THAT(w, Catch::Contains("5 of 9 data rows are bad"));
      CHECK_THAT(w, Catch::Contains("non_finite: 5 (lines 5, 6, 7, 8, 9)"));
      CHECK(e.report().issue(RowIssue::non_finite).first_lines == nan_lines);
      CHECK(e.report().accepted_rows == 4);
    }
  }
  SECTION("exactly half bad is kept (the rule is > 50 %)") {
    Text t;
    for (int k = 0; k < 5; ++k) t.add(pose_line(std::to_string(1000 * (k + 1)), 0.1 * k, 10));
    for (int k = 0; k < 5; ++k) t.add("1 2 3");
    std::istringstream in(t.str());
    const OtsRecording rec = read_pose_lines(in, "half.txt");
    CHECK(rec.samples.size() == 5);
    CHECK(rec.report.issue(RowIssue::wrong_column_count).count == 5);
  }
  SECTION("a configured fraction") {
    Text t;
    for (int k = 0; k < 8; ++k) t.add(pose_line(std::to_string(1000 * (k + 1)), 0.1 * k, 10));
    t.add(pose_line("100", 0.1, 10));  // backwards: 1 of 9 = 11 %
    ReadOptions strict;
    strict.max_bad_fraction = 0.1;
    std::istringstream in(t.str());
    CHECK_THROWS_AS(read_pose_lines(in, "strict.txt", strict), RecordingError);
    std::istringstream again(t.str());
    CHECK(read_pose_lines(again, "default.txt").samples.size() == 8);
  }
  SECTION("no data at all") {
    std::istringstream in("# only a comment\n\n");
    CHECK_THROWS_WITH(read_pose_lines(in, "empty.txt"), Catch::Contains("empty.txt: rejected: no data rows in 2 line(s)"));
    std::istringstream none("");
    CHECK_THROWS_WITH(read_pose_lines(none, "none.txt"), Catch::Contains("no data rows in 0 line(s) (an empty file)"));
  }
  SECTION("a missing file") {
    CHECK_THROWS_WITH(read_pose_lines("/nonexistent/poses.txt"), Catch::Contains("cannot open"));
  }
  SECTION("only the first few line numbers are kept, the count is complete") {
    Text t;
    for (int k = 0; k < 30; ++k) t.add(pose_line(std::to_string(1000 * (k + 1)), 0.01 * k, 10));
    for (int k = 0; k < 20; ++k) t.add("garbage");
    std::istringstream in(t.str());
    const OtsRecording rec = read_pose_lines(in, "many.txt");
    const IssueCount& ic = rec.report.issue(RowIssue::wrong_column_count);
    CHECK(ic.count == 20);
    CHECK(ic.first_lines.size() == ReadOptions{}.lines_kept);
    CHECK(ic.first_lines.front() == 31);
    CHECK_THAT(rec.report.summary(), Catch::EndsWith(", ...)"));
  }
}

TEST_CASE("recording: CSV rows with bad quaternions, numbers and times are counted", "[recording]") {
  Text t;
  t.add("t,qw,qx,qy,qz,x,y,z");
  const auto row = [](const std::string& time, const Quat& q, const std::string& x = "0.1") {
    std::ostringstream s;
    s << std::setprecision(17) << time << "," << q.w() << "," << q.x() << "," << q.y() << "," << q.z()
      << "," << x << ",0.2,0.3";
    return s.str();
  };
  const Quat q(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()));
  const Quat q_off(1.01 * q.w(), 1.01 * q.x(), 1.01 * q.y(), 1.01 * q.z());            // |q| = 1.01
  const Quat q_small(1.0001 * q.w(), 1.0001 * q.x(), 1.0001 * q.y(), 1.0001 * q.z());  // 1e-4 off
  const Quat q_tiny(q.w() * (1 + 1e-9), q.x() * (1 + 1e-9), q.y() * (1 + 1e-9), q.z() * (1 + 1e-9));
  for (int k = 0; k < 10; ++k) t.add(row("0." + std::to_string(k), q));
  const std::size_t l_rot = t.add(row("1.0", q_off));
  const std::size_t l_small = t.add(row("1.1", q_small));
  t.add(row("1.2", q_tiny));
  const std::size_t l_count = t.add("1.3,1,0,0,0,0.1,0.2");
  const std::size_t l_nan = t.add(row("1.4", q, "NaN"));
  const std::size_t l_inf = t.add(row("1.5", q, "-inf"));
  const std::size_t l_text = t.add(row("1.6", q, "0.1mm"));
  const std::size_t l_time = t.add(row("soon", q));
  const std::size_t l_dup = t.add(row("1.2", q));
  std::istringstream in(t.str());
  const OtsRecording rec = read_ots_csv(in, "q.csv", ColumnMapping::parse("time=t,quat=qw,qx,qy,qz,pos=x,y,z"));
  const ReadReport& r = rec.report;
  CHECK(r.accepted_rows == 12);
  CHECK(r.issue(RowIssue::non_unit_rotation).first_lines == std::vector<std::size_t>{l_rot});
  CHECK(r.issue(RowIssue::wrong_column_count).first_lines == std::vector<std::size_t>{l_count});
  CHECK(r.issue(RowIssue::non_finite).first_lines == std::vector<std::size_t>{l_nan, l_inf});
  CHECK(r.issue(RowIssue::unparsable_number).first_lines == std::vector<std::size_t>{l_text, l_time});
  CHECK(r.issue(RowIssue::duplicate_timestamp).first_lines == std::vector<std::size_t>{l_dup});
  // Within tolerance the quaternion is normalised and kept; only the 1e-4 one is worth noting
  // (the 1e-9 one is print rounding).
  CHECK(r.rotations_normalised.first_lines == std::vector<std::size_t>{l_small});
  CHECK(r.max_rotation_defect == Approx(1e-4).epsilon(1e-6));
  CHECK(rec.samples[10].q_OM.norm() == Approx(1.0).epsilon(1e-15));
  CHECK(rec.samples[10].q_OM.angularDistance(q) < 1e-12);
  CHECK(rec.samples[10].t_ns == 1'100'000'000);
}

TEST_CASE("recording: column-mapping variants read the same poses", "[recording]") {
  // Reference: the first 60 poses of the real recording.
  OtsRecording ref = read_pose_lines(kPivotFile);
  ref.samples.resize(60);
  std::ostringstream wxyz_m, xyzw_mm, matrix_tab, quat_us;
  wxyz_m << "time_s,qw,qx,qy,qz,px_m,py_m,pz_m\n";
  xyzw_mm << "# exported by some tracker\n\"Time [ms]\";\"QX\";\"QY\";\"QZ\";\"Q0\";\"Tx\";\"Ty\";\"Tz\"\n";
  for (const OtsSample& s : ref.samples) {
    const Quat& q = s.q_OM;
    const Vec3 p = s.p_OM_O;
    const Vec3 p_mm = p * 1e3;
    const Mat3 R = q.toRotationMatrix();
    wxyz_m << std::setprecision(17) << ns_in(s.t_ns, 1'000'000'000, 9) << "," << q.w() << "," << q.x() << ","
           << q.y() << "," << q.z() << "," << p.x() << "," << p.y() << "," << p.z() << "\n";
    xyzw_mm << std::setprecision(17) << ns_in(s.t_ns, 1'000'000, 6) << ";" << q.x() << ";" << q.y() << ";"
            << q.z() << ";" << q.w() << ";" << p_mm.x() << ";" << p_mm.y() << ";" << p_mm.z() << "\n";
    matrix_tab << std::setprecision(17) << p.x() << "\t" << p.y() << "\t" << p.z();
    for (int k = 0; k < 9; ++k) matrix_tab << "\t" << R(k / 3, k % 3);
    matrix_tab << "\t" << s.t_ns << "\n";
    // Sign-flipped quaternion (same rotation), time in us.
    quat_us << std::setprecision(17) << ns_in(s.t_ns, 1000, 3) << " " << -q.w() << " " << -q.x() << " "
            << -q.y() << " " << -q.z() << " " << p.x() << " " << p.y() << " " << p.z() << "\n";
  }
  std::istringstream a(wxyz_m.str()), b(xyzw_mm.str()), c(matrix_tab.str()), d(quat_us.str());
  check_same_poses(
      read_ots_csv(a, "wxyz_m", ColumnMapping::parse("time=time_s:s,quat=qw,qx,qy,qz:wxyz,pos=px_m,py_m,pz_m:m"))
          .samples,
      ref.samples);
  check_same_poses(read_ots_csv(b, "xyzw_mm",
                                ColumnMapping::parse("delim=semicolon,time=Time [ms]:ms,quat=QX,QY,QZ,Q0:xyzw,"
                                                     "pos=Tx,Ty,Tz:mm"))
                       .samples,
                   ref.samples);
  check_same_poses(read_ots_csv(c, "matrix_tab",
                                ColumnMapping::parse("delim=tab,time=#12:ns,rot=#3,#4,#5,#6,#7,#8,#9,#10,#11,"
                                                     "pos=#0,#1,#2"))
                       .samples,
                   ref.samples);
  check_same_poses(
      read_ots_csv(d, "quat_us", ColumnMapping::parse("delim=space,time=#0:us,quat=#1,#2,#3,#4,pos=#5,#6,#7"))
          .samples,
      ref.samples);
}

TEST_CASE("recording: a visible column marks occluded rows whose pose is not read", "[recording]") {
  std::istringstream in(
      "t,state,n,qw,qx,qy,qz,x,y,z\n"
      "0.00,1,4,1,0,0,0,0.1,0.2,0.3\n"
      "0.05,0,0,nan,nan,nan,nan,nan,nan,nan\n"
      "0.10,0,2,,,,,,,\n"
      "0.15,1,3,0,1,0,0,0.1,0.2,0.3\n");
  const OtsRecording rec =
      read_ots_csv(in, "vis.csv", ColumnMapping::parse("time=t,visible=state,spheres=n,quat=qw,qx,qy,qz,pos=x,y,z"));
  REQUIRE(rec.samples.size() == 4);
  CHECK(rec.report.skipped_rows() == 0);
  CHECK(rec.samples[0].visible);
  CHECK(rec.samples[0].spheres_seen == 4);
  CHECK_FALSE(rec.samples[1].visible);
  CHECK_FALSE(rec.samples[2].visible);
  CHECK(rec.samples[2].spheres_seen == 2);
  CHECK(rec.samples[2].t_ns == 100'000'000);
  CHECK(rec.samples[3].visible);
  CHECK(rec.samples[3].q_OM.angularDistance(Quat(0, 1, 0, 0)) < 1e-15);
}

TEST_CASE("recording: IMU CSV in deg/s and g0 reads the same as rad/s and m/s^2", "[recording]") {
  std::ostringstream si, deg;
  si << "t,gx,gy,gz,ax,ay,az\n";
  deg << "t,gx,gy,gz,ax,ay,az\n";
  for (int k = 0; k < 20; ++k) {
    const Vec3 w(0.01 * k, -0.02 * k, 0.5);
    const Vec3 f(0.1, -0.2 * k, 9.80665);
    const std::string t = ns_in(10'000'000LL * (k + 1), 1'000'000'000, 9);  // 10 ms steps from 0.01 s
    si << std::setprecision(17) << t << "," << w.x() << "," << w.y() << "," << w.z() << "," << f.x() << ","
       << f.y() << "," << f.z() << "\n";
    const Vec3 w_deg = w * kDegPerRad, f_g = f / kStandardGravity;
    deg << std::setprecision(17) << t << "," << w_deg.x() << "," << w_deg.y() << "," << w_deg.z() << ","
        << f_g.x() << "," << f_g.y() << "," << f_g.z() << "\n";
  }
  std::istringstream a(si.str()), b(deg.str());
  const ImuRecording r_si = read_imu_csv(a, "si", ColumnMapping::parse("time=t,gyro=gx,gy,gz,accel=ax,ay,az"), ImuId::I1);
  const ImuRecording r_deg = read_imu_csv(
      b, "deg", ColumnMapping::parse("time=t,gyro=gx,gy,gz:deg/s,accel=ax,ay,az:g0"), ImuId::I1);
  REQUIRE(r_si.samples.size() == 20);
  REQUIRE(r_deg.samples.size() == 20);
  for (std::size_t i = 0; i < 20; ++i) {
    CHECK(r_si.samples[i].t_ns == r_deg.samples[i].t_ns);
    CHECK(r_si.samples[i].imu == ImuId::I1);
    CHECK((r_si.samples[i].gyro_rad_s - r_deg.samples[i].gyro_rad_s).norm() < 1e-14);
    CHECK((r_si.samples[i].accel_m_s2 - r_deg.samples[i].accel_m_s2).norm() < 1e-13);
  }
  CHECK(r_si.samples[0].t_ns == 10'000'000);
  CHECK(r_si.samples[19].accel_m_s2.z() == Approx(9.80665));
  CHECK(r_si.report.median_spacing_ns == 10'000'000);
}

TEST_CASE("recording: plain IMU text reads the Xsens files at the same instants", "[recording]") {
  const ImuTextSeries acc = read_imu_text(kXsensAcc);
  const ImuTextSeries gyro = read_imu_text(kXsensGyro);
  CHECK(acc.t_ns.size() == 51175);
  CHECK(acc.report.skipped_rows() == 0);
  CHECK(acc.t_ns.front() == 29'840'000);  // "0.029840"
  CHECK(acc.values.front() == Vec3(33108, 33329, 36429));
  CHECK(gyro.values.back() == Vec3(48789, 17563, 13676));
  CHECK(gyro.t_ns.back() == 511'718'000'000);
  // 100 Hz, and the two files share their timestamps exactly (exact decimal parsing).
  CHECK(static_cast<double>(acc.report.median_spacing_ns) * 1e-6 == Approx(10.0).margin(0.1));
  CHECK(acc.t_ns == gyro.t_ns);
}

TEST_CASE("recording: header columns are resolved by name or reported missing", "[recording]") {
  const auto m = ColumnMapping::parse("time=t,quat=qw,qx,qy,qz,pos=x,y,nope");
  std::istringstream in("t,qw,qx,qy,qz,x,y,z\n0,1,0,0,0,0,0,0\n");
  CHECK_THROWS_WITH(read_ots_csv(in, "h.csv", m),
                    Catch::Contains("no column named \"nope\"") && Catch::Contains("\"z\""));
  const auto beyond = ColumnMapping::parse("header=yes,time=#0,quat=#1,#2,#3,#4,pos=#5,#6,#9");
  std::istringstream in2("t,qw,qx,qy,qz,x,y,z\n0,1,0,0,0,0,0,0\n");
  CHECK_THROWS_WITH(read_ots_csv(in2, "h.csv", beyond), Catch::Contains("#9 is beyond the header's 8 columns"));
  // An OTS reader needs a pose; an IMU reader gyro and accel.
  std::istringstream in3("t\n0\n");
  CHECK_THROWS_AS(read_ots_csv(in3, "h.csv", ColumnMapping::parse("time=t")), std::invalid_argument);
  CHECK_THROWS_AS(read_imu_csv(in3, "h.csv", m, ImuId::I2), std::invalid_argument);
}

TEST_CASE("recording: column-mapping spec parses, round-trips and names its errors", "[recording]") {
  const auto m = ColumnMapping::parse("time=t:s,quat=qw,qx,qy,qz:wxyz,pos=px,py,pz:mm");
  CHECK(m.time == ColumnRef{"t", -1});
  CHECK(m.time_unit == TimeUnit::s);
  CHECK(m.orientation_format == OrientationFormat::quat_wxyz);
  CHECK(m.orientation.size() == 4);
  CHECK(m.orientation[3].name == "qz");
  CHECK(m.position_unit == LengthUnit::mm);
  CHECK(m.has_header);
  CHECK(m.delimiter == ',');
  CHECK(m.has_pose());
  CHECK_FALSE(m.has_imu());

  for (const char* spec : {"time=t:s,quat=qw,qx,qy,qz:wxyz,pos=px,py,pz:mm",
                           "delim=tab,time=#3:us,rot=#4,#5,#6,#7,#8,#9,#10,#11,#12,pos=#0,#1,#2:m,columns=13",
                           "delim=semicolon,comment=none,time=T,gyro=a,b,c:deg/s,accel=d,e,f:g0",
                           "time=t:ns,quat=x,y,z,w:xyzw,pos=1,2,3,visible=ok,spheres=n"}) {
    INFO(spec);
    const ColumnMapping a = ColumnMapping::parse(spec);
    CHECK(ColumnMapping::parse(a.to_spec()) == a);
  }
  CHECK(ColumnMapping::parse("time=#0,pos=#1,#2,#3").has_header == false);

  using Catch::Contains;
  CHECK_THROWS_WITH(ColumnMapping::parse("time=t,colour=red"), Contains("unknown key \"colour\""));
  CHECK_THROWS_WITH(ColumnMapping::parse("time=t,quat=a,b,c"), Contains("quat takes 4 column(s), got 3"));
  CHECK_THROWS_WITH(ColumnMapping::parse("time=t:minutes"), Contains("unknown option \":minutes\" for time"));
  CHECK_THROWS_WITH(ColumnMapping::parse("time=t,pos=a,b,c:cm"), Contains("(allowed: m, mm)"));
  CHECK_THROWS_WITH(ColumnMapping::parse("time=t,time=u"), Contains("key \"time\" given twice"));
  CHECK_THROWS_WITH(ColumnMapping::parse("header=no,time=t"), Contains("given by name but header=no"));
  CHECK_THROWS_WITH(ColumnMapping::parse("pos=#1,#2,#3"), Contains("no time=COLUMN"));
  CHECK_THROWS_WITH(ColumnMapping::parse("t,time=t"), Contains("comes before any key="));
  CHECK_THROWS_WITH(ColumnMapping::parse("time=t,,pos=a,b,c"), Contains("empty item"));
  CHECK_THROWS_WITH(ColumnMapping::parse("time=#x"), Contains("\"#x\""));
  CHECK_THROWS_WITH(ColumnMapping::parse("time=t,quat=a,b,c,d,rot=#1,#2,#3,#4,#5,#6,#7,#8,#9"),
                    Contains("quat or rot, not both"));
  CHECK_THROWS_WITH(ColumnMapping::parse("delim=colon,time=#0"), Contains("unknown delim \"colon\""));
}

TEST_CASE("recording: timestamps parse exactly from decimal text", "[recording]") {
  TimeNs t = 0;
  // 1378476416.922755200 s as a double is off by ~100 ns; the decimal parse is exact.
  REQUIRE(parse_time_ns("1378476416.922755200", TimeUnit::s, t));
  CHECK(t == 1378476416922755200LL);
  REQUIRE(parse_time_ns("1378476416922755200", TimeUnit::ns, t));
  CHECK(t == 1378476416922755200LL);
  REQUIRE(parse_time_ns("1.5e-3", TimeUnit::s, t));
  CHECK(t == 1'500'000);
  REQUIRE(parse_time_ns("+45.0000005", TimeUnit::ms, t));  // half a ns rounds away from zero
  CHECK(t == 45'000'001);
  REQUIRE(parse_time_ns("-0.0000000005", TimeUnit::s, t));
  CHECK(t == -1);
  REQUIRE(parse_time_ns("0.0000000004", TimeUnit::s, t));
  CHECK(t == 0);
  REQUIRE(parse_time_ns(" 12 ", TimeUnit::us, t));
  CHECK(t == 12'000);
  REQUIRE(parse_time_ns(".25", TimeUnit::s, t));
  CHECK(t == 250'000'000);
  CHECK_FALSE(parse_time_ns("abc", TimeUnit::s, t));
  CHECK_FALSE(parse_time_ns("1.2.3", TimeUnit::s, t));
  CHECK_FALSE(parse_time_ns("nan", TimeUnit::s, t));
  CHECK_FALSE(parse_time_ns("", TimeUnit::s, t));
  CHECK_FALSE(parse_time_ns("1e10", TimeUnit::s, t));  // 1e19 ns > int64 max 9.22e18
  REQUIRE(parse_time_ns("9.2e9", TimeUnit::s, t));
  CHECK(t == 9'200'000'000'000'000'000LL);
}

TEST_CASE("Hostile recordings: only regular files of bounded size, lines of bounded length",
          "[recording]") {
  const auto m = ColumnMapping::parse("time=t,quat=qw,qx,qy,qz,pos=x,y,z");
  // A device that never ends, and a directory: refused before a byte is read.
  CHECK_THROWS_WITH(read_ots_csv(std::filesystem::path("/dev/zero"), m), Catch::Contains("not a regular file"));
  CHECK_THROWS_WITH(read_imu_text(std::filesystem::temp_directory_path()), Catch::Contains("is a directory"));
  // A 2 GB sparse file: refused by its size at once.
  const auto dir = std::filesystem::temp_directory_path() / ("otsimu-hostile-rec-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto sparse = dir / "sparse.csv";
  { std::ofstream f(sparse); }
  std::filesystem::resize_file(sparse, std::uintmax_t{2} << 30);
  CHECK_THROWS_WITH(read_imu_text(sparse), Catch::Contains("MiB limit"));
  // Below the cap but one endless line: refused after kMaxLineBytes, not read whole.
  std::filesystem::resize_file(sparse, std::uintmax_t{300} << 20);
  CHECK_THROWS_WITH(read_ots_csv(sparse, m), Catch::Contains("line 1 is longer than"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("A UTF-8 byte order mark before the header is dropped, and header names in messages are visible",
          "[recording]") {
  std::istringstream in("\xEF\xBB\xBFt,qw,qx,qy,qz,x,y,z\n0,1,0,0,0,0,0,0\n1,1,0,0,0,0,0,0\n");
  const OtsRecording rec = read_ots_csv(in, "bom.csv", ColumnMapping::parse("time=t,quat=qw,qx,qy,qz,pos=x,y,z"));
  CHECK(rec.samples.size() == 2);
  // A name that is not in the header: non-printable bytes shown, a long header cut.
  std::string header = "\x01t";
  for (int i = 0; i < 1000; ++i) header += ",c" + std::to_string(i);
  std::istringstream wide(header + "\n");
  try {
    read_ots_csv(wide, "wide.csv", ColumnMapping::parse("time=t,quat=qw,qx,qy,qz,pos=x,y,z"));
    FAIL("no error");
  } catch (const RecordingError& e) {
    const std::string what = e.what();
    CHECK(what.find("\"\\x01t\"") != std::string::npos);
    CHECK(what.find("1001 columns") != std::string::npos);
    CHECK(what.size() < 600);
  }
}
