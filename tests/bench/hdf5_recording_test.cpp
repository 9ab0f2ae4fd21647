#include "bench/io/hdf5_recording.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "tests/support/temp_dir.hpp"

using namespace otsimu;
using namespace otsimu::recording;
using Catch::Contains;

namespace {

namespace fs = std::filesystem;

const fs::path kBroad = fs::path(OTSIMU_SHARED_DATA_DIR) / "broad";
const double kNaN = std::numeric_limits<double>::quiet_NaN();

// Objects the HDF5 library holds open, in every file: 0 when the reader closed all it opened.
ssize_t open_hdf5_objects() { return H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL); }

// ---- writing small files with the C API -------------------------------------------------------

// One HDF5 file being written; closed when the writer goes.
class H5Out {
 public:
  explicit H5Out(const fs::path& path) : file_(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)) {
    REQUIRE(file_ >= 0);
  }
  ~H5Out() { H5Fclose(file_); }
  H5Out(const H5Out&) = delete;
  H5Out& operator=(const H5Out&) = delete;
  hid_t id() const { return file_; }

  // rows x cols doubles (row-major); cols = 0 writes a vector of `rows`.
  void doubles(const std::string& name, std::size_t rows, std::size_t cols, const std::vector<double>& v,
               hid_t dcpl = H5P_DEFAULT) {
    REQUIRE(v.size() == rows * std::max<std::size_t>(cols, 1));
    write(name, rows, cols, H5T_NATIVE_DOUBLE, v.data(), dcpl);
  }
  void bytes(const std::string& name, const std::vector<std::uint8_t>& v) {
    write(name, v.size(), 0, H5T_NATIVE_UINT8, v.data(), H5P_DEFAULT);
  }
  // A scalar double attribute on `obj` (the root group: id()).
  static void attribute(hid_t obj, const std::string& name, double value) {
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t attr = H5Acreate2(obj, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT);
    REQUIRE(attr >= 0);
    REQUIRE(H5Awrite(attr, H5T_NATIVE_DOUBLE, &value) >= 0);
    H5Aclose(attr);
    H5Sclose(space);
  }
  void dataset_attribute(const std::string& dataset, const std::string& name, double value) {
    const hid_t ds = H5Dopen2(file_, dataset.c_str(), H5P_DEFAULT);
    REQUIRE(ds >= 0);
    attribute(ds, name, value);
    H5Dclose(ds);
  }

 private:
  void write(const std::string& name, std::size_t rows, std::size_t cols, hid_t mem_type, const void* data,
             hid_t dcpl) {
    const hsize_t dims[2] = {rows, cols};
    const hid_t space = H5Screate_simple(cols ? 2 : 1, dims, nullptr);
    const hid_t file_type = mem_type == H5T_NATIVE_DOUBLE ? H5T_IEEE_F64LE : H5T_STD_U8LE;
    const hid_t ds = H5Dcreate2(file_, name.c_str(), file_type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    REQUIRE(ds >= 0);
    REQUIRE(H5Dwrite(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0);
    H5Dclose(ds);
    H5Sclose(space);
  }
  hid_t file_;
};

// A BROAD-like recording of n rows that tests damage before writing: rotation about z by
// 0.01 rad per row, position (0.1 i, 0, 1) m, movement from the middle on.
struct Rows {
  std::size_t n;
  std::vector<double> gyro, accel, quat, pos;
  std::vector<std::uint8_t> movement;

  explicit Rows(std::size_t rows) : n(rows) {
    for (std::size_t i = 0; i < n; ++i) {
      const double a = 0.01 * static_cast<double>(i);
      gyro.insert(gyro.end(), {0.01 * static_cast<double>(i), 0.02, -0.03});
      accel.insert(accel.end(), {0.0, 0.1, 9.81});
      quat.insert(quat.end(), {std::cos(a / 2), 0.0, 0.0, std::sin(a / 2)});
      pos.insert(pos.end(), {0.1 * static_cast<double>(i), 0.0, 1.0});
      movement.push_back(i >= n / 2 ? 1 : 0);
    }
  }
  void set_quat(std::size_t i, double w, double x, double y, double z) {
    quat[4 * i] = w;
    quat[4 * i + 1] = x;
    quat[4 * i + 2] = y;
    quat[4 * i + 3] = z;
  }
  Quat expected_quat(std::size_t i) const {
    const double a = 0.01 * static_cast<double>(i);
    return Quat(Eigen::AngleAxisd(a, Vec3::UnitZ()));
  }
};

// Writes the BROAD dataset names; rate <= 0 leaves the rate attribute out.
fs::path write_rows(const otsimu::testing::TempDir& dir, const std::string& name, const Rows& r, double rate = 100.0) {
  const fs::path path = dir.path / name;
  H5Out out(path);
  out.doubles("imu_gyr", r.n, 3, r.gyro);
  out.doubles("imu_acc", r.n, 3, r.accel);
  out.doubles("opt_quat", r.n, 4, r.quat);
  out.doubles("opt_pos", r.n, 3, r.pos);
  out.bytes("movement", r.movement);
  if (rate > 0) H5Out::attribute(out.id(), "sampling_rate", rate);
  return path;
}

// ---- the CSV conversions beside the BROAD files -------------------------------------------------

struct Trial {
  const char* name;
  std::size_t rows;  // samples in the HDF5 file
  std::size_t lost;  // rows with a NaN quaternion
  TimeNs max_ots_spacing_ns;  // the longest occlusion inside the optical stream, plus one period
  double move_from_s, move_to_s;  // first and last movement sample (README, 0.1 s)
};
// Row counts from h5dump; lost = rows minus the optical.csv rows, nearly all before the optical
// stream starts and after it ends, plus one gap of 5 rows (17.5 ms) in trials 03 and 11;
// movement from the README.
const Trial kTrials[] = {
    {"03_undisturbed_slow_rotation_C", 58412, 4086, 21'000'000, 45.7, 166.0},
    {"09_undisturbed_fast_rotation_with_breaks_B", 53711, 701, 3'500'000, 30.1, 166.8},
    {"11_undisturbed_slow_translation_B", 54214, 2676, 21'000'000, 32.8, 154.3},
};

// Relative agreement with a value printed to 9 significant digits.
bool near9(double a, double b) { return std::abs(a - b) <= 1e-8 * std::abs(b) + 1e-15; }

// optical.csv's last column (movement) by t_ns.
std::vector<std::pair<TimeNs, int>> csv_movement(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);  // header
  std::vector<std::pair<TimeNs, int>> out;
  while (std::getline(in, line)) {
    const std::size_t comma = line.find(',');
    out.emplace_back(std::stoll(line.substr(0, comma)), std::stoi(line.substr(line.rfind(',') + 1)));
  }
  return out;
}

}  // namespace

TEST_CASE("hdf5: the three BROAD trials agree row for row with their CSV conversions", "[hdf5]") {
  for (const Trial& trial : kTrials) {
    INFO(trial.name);
    const fs::path h5 = kBroad / (std::string(trial.name) + ".hdf5");
    const Hdf5Recording rec = read_hdf5_recording(h5);
    CHECK(open_hdf5_objects() == 0);

    // The rate: root attribute sampling_rate = 285.714... Hz, exactly 2000/7 (a 3.5 ms period).
    CHECK(rec.rate_hz == Approx(285.714).margin(1e-3));
    CHECK(rec.rate_hz == Approx(2000.0 / 7.0).epsilon(1e-15));

    // IMU: every row, at t = i / rate.
    REQUIRE(rec.imu.size() == trial.rows);
    CHECK(rec.imu_report.lines == trial.rows);
    CHECK(rec.imu_report.data_rows == trial.rows);
    CHECK(rec.imu_report.accepted_rows == trial.rows);
    CHECK(rec.imu_report.skipped_rows() == 0);
    CHECK(rec.imu_report.source == h5.string() + ":imu_gyr+imu_acc");
    CHECK(rec.imu.front().t_ns == 0);
    CHECK(rec.imu[1].t_ns == 3'500'000);
    CHECK(rec.imu[1000].t_ns == std::llround(1000 * 1e9 / rec.rate_hz));
    CHECK(rec.imu.back().t_ns == static_cast<TimeNs>(trial.rows - 1) * 3'500'000);
    CHECK(rec.imu_report.median_spacing_ns == 3'500'000);
    CHECK(rec.imu_report.min_spacing_ns == 3'500'000);
    CHECK(rec.imu_report.max_spacing_ns == 3'500'000);
    CHECK(rec.imu.front().imu == ImuId::I2);

    const ImuRecording imu_csv = read_imu_csv(kBroad / trial.name / "imu.csv",
                                              ColumnMapping::parse("time=t_ns:ns,gyro=gx,gy,gz,accel=ax,ay,az"), ImuId::I2);
    REQUIRE(imu_csv.samples.size() == rec.imu.size());
    std::size_t imu_differ = 0;
    for (std::size_t i = 0; i < rec.imu.size(); ++i) {
      const ImuSample& a = rec.imu[i];
      const ImuSample& b = imu_csv.samples[i];
      bool same = a.t_ns == b.t_ns;
      for (int k = 0; k < 3; ++k) {
        same = same && near9(a.gyro_rad_s[k], b.gyro_rad_s[k]) && near9(a.accel_m_s2[k], b.accel_m_s2[k]);
      }
      imu_differ += same ? 0 : 1;
    }
    CHECK(imu_differ == 0);
    CHECK(rec.imu.front().gyro_rad_s.x() == Approx(imu_csv.samples.front().gyro_rad_s.x()).epsilon(1e-8));
    CHECK(rec.imu.back().accel_m_s2.z() == Approx(imu_csv.samples.back().accel_m_s2.z()).epsilon(1e-8));

    // Optical: the NaN rows are occlusions (not bad rows) and optical.csv leaves them out.
    CHECK(rec.ots_lost == trial.lost);
    REQUIRE(rec.ots.size() == trial.rows - trial.lost);
    CHECK(rec.ots_report.lines == trial.rows);
    CHECK(rec.ots_report.data_rows == trial.rows - trial.lost);
    CHECK(rec.ots_report.skipped_rows() == 0);
    CHECK(rec.ots_report.source == h5.string() + ":opt_quat+opt_pos");
    CHECK(rec.ots_report.median_spacing_ns == 3'500'000);
    CHECK(rec.ots_report.min_spacing_ns == 3'500'000);
    CHECK(rec.ots_report.max_spacing_ns == trial.max_ots_spacing_ns);
    const OtsRecording ots_csv =
        read_ots_csv(kBroad / trial.name / "optical.csv", ColumnMapping::parse("time=t_ns:ns,quat=qw,qx,qy,qz,pos=px,py,pz"));
    REQUIRE(ots_csv.samples.size() == rec.ots.size());
    std::size_t ots_differ = 0;
    double max_angle = 0, max_dp = 0;
    for (std::size_t i = 0; i < rec.ots.size(); ++i) {
      const OtsSample& a = rec.ots[i];
      const OtsSample& b = ots_csv.samples[i];
      ots_differ += (a.t_ns == b.t_ns && a.arrival_ns == a.t_ns && a.visible && a.spheres_seen == 0) ? 0 : 1;
      max_angle = std::max(max_angle, a.q_OM.angularDistance(b.q_OM));
      max_dp = std::max(max_dp, (a.p_OM_O - b.p_OM_O).norm());
    }
    CHECK(ots_differ == 0);
    CHECK(max_angle < 1e-7);
    CHECK(max_dp < 1e-7);
    CHECK(rec.ots.front().t_ns == ots_csv.samples.front().t_ns);
    CHECK(rec.ots.back().t_ns == ots_csv.samples.back().t_ns);
    CHECK(rec.ots.front().q_OM.w() == Approx(ots_csv.samples.front().q_OM.w()).epsilon(1e-8));
    CHECK(rec.ots.back().p_OM_O.z() == Approx(ots_csv.samples.back().p_OM_O.z()).epsilon(1e-8));

    // Movement: one flag per row, the CSV's column at the visible rows, phases as the README says.
    REQUIRE(rec.movement.size() == trial.rows);
    REQUIRE(rec.movement_t_ns.size() == trial.rows);
    CHECK(rec.movement_t_ns.back() == rec.imu.back().t_ns);
    std::size_t movement_differ = 0;
    for (const auto& [t, m] : csv_movement(kBroad / trial.name / "optical.csv")) {
      const std::size_t i = static_cast<std::size_t>(t / 3'500'000);
      movement_differ += (rec.movement_t_ns[i] == t && rec.movement[i] == m) ? 0 : 1;
    }
    CHECK(movement_differ == 0);
    const auto first = std::find(rec.movement.begin(), rec.movement.end(), 1);
    const auto last = std::find(rec.movement.rbegin(), rec.movement.rend(), 1);
    REQUIRE(first != rec.movement.end());
    CHECK(ns_to_s(rec.movement_t_ns[static_cast<std::size_t>(first - rec.movement.begin())]) ==
          Approx(trial.move_from_s).margin(0.1));
    CHECK(ns_to_s(rec.movement_t_ns[trial.rows - 1 - static_cast<std::size_t>(last - rec.movement.rbegin())]) ==
          Approx(trial.move_to_s).margin(0.1));
  }
}

TEST_CASE("hdf5: layout specs parse and round-trip and name their errors", "[hdf5]") {
  const Hdf5Layout broad = Hdf5Layout::broad();
  CHECK(broad == Hdf5Layout{});
  CHECK(Hdf5Layout::parse("broad") == broad);
  CHECK(Hdf5Layout::parse(" broad ") == broad);
  CHECK(Hdf5Layout::parse("gyro=imu_gyr,accel=imu_acc,quat=opt_quat,pos=opt_pos,movement=movement,rate=sampling_rate") ==
        broad);
  CHECK(broad.to_spec() == "gyro=imu_gyr,accel=imu_acc,quat=opt_quat,pos=opt_pos,movement=movement,rate=sampling_rate");

  const Hdf5Layout minimal = Hdf5Layout::parse("gyro = /imu/g , accel=/imu/a,quat=q:xyzw,rate_hz=100");
  CHECK(minimal.gyro == "/imu/g");
  CHECK(minimal.accel == "/imu/a");
  CHECK(minimal.quat == "q");
  CHECK_FALSE(minimal.quat_wxyz);
  CHECK(minimal.pos.empty());
  CHECK(minimal.movement.empty());
  CHECK(minimal.rate.empty());
  CHECK(minimal.rate_hz == 100.0);
  CHECK(Hdf5Layout::parse("gyro=g,accel=a,quat=q:wxyz").quat_wxyz);

  for (const char* spec : {"gyro=g,accel=a,quat=q", "gyro=g,accel=a,quat=q:xyzw,pos=p,rate_hz=285.71428571428572",
                           "gyro=g,accel=a,quat=q,movement=m,rate=fs"}) {
    INFO(spec);
    const Hdf5Layout l = Hdf5Layout::parse(spec);
    CHECK(Hdf5Layout::parse(l.to_spec()) == l);
  }
  CHECK(Hdf5Layout::parse(broad.to_spec()) == broad);

  CHECK_THROWS_AS(Hdf5Layout::parse("gyro=g,accel=a,quat=q,colour=red"), std::invalid_argument);
  CHECK_THROWS_WITH(Hdf5Layout::parse("gyro=g,accel=a,quat=q,colour=red"), Contains("unknown key \"colour\""));
  CHECK_THROWS_WITH(Hdf5Layout::parse("gyro=g,accel=a,quat=q,rat=fs"), Contains("unknown key \"rat\""));
  CHECK_THROWS_WITH(Hdf5Layout::parse("gyro=g,quat=q"), Contains("needs key \"accel\""));
  CHECK_THROWS_WITH(Hdf5Layout::parse("accel=a,quat=q,pos=p"), Contains("needs key \"gyro\""));
  CHECK_THROWS_WITH(Hdf5Layout::parse("gyro=g,accel=a"), Contains("needs key \"quat\""));
  CHECK_THROWS_WITH(Hdf5Layout::parse("gyro=g,gyro=h,accel=a,quat=q"), Contains("key \"gyro\" given twice"));
  CHECK_THROWS_WITH(Hdf5Layout::parse("gyro=g,accel=a,quat=q:zyx"), Contains("unknown option \":zyx\" for quat"));
  CHECK_THROWS_WITH(Hdf5Layout::parse("gyro=g:deg,accel=a,quat=q"), Contains("key \"gyro\" takes no ':' option"));
  CHECK_THROWS_WITH(Hdf5Layout::parse("gyro=,accel=a,quat=q"), Contains("key \"gyro\" has an empty value"));
  CHECK_THROWS_WITH(Hdf5Layout::parse("gyro=g,,accel=a,quat=q"), Contains("empty item"));
  CHECK_THROWS_WITH(Hdf5Layout::parse("gyro=g,accel=a,quat=q,"), Contains("empty item"));
  CHECK_THROWS_WITH(Hdf5Layout::parse("brod"), Contains("unknown preset \"brod\""));
  CHECK_THROWS_WITH(Hdf5Layout::parse(""), Contains("empty"));
  CHECK_THROWS_WITH(Hdf5Layout::parse("gyro=g,accel,quat=q"), Contains("\"accel\" is not key=value"));
  CHECK_THROWS_WITH(Hdf5Layout::parse("gyro=g=h,accel=a,quat=q"), Contains("names may not contain"));
  CHECK_THROWS_WITH(Hdf5Layout::parse("gyro=g,accel=a,quat=q,rate_hz=fast"), Contains("rate_hz \"fast\""));
  CHECK_THROWS_WITH(Hdf5Layout::parse("gyro=g,accel=a,quat=q,rate_hz=0"), Contains("rate_hz \"0\""));
  CHECK_THROWS_WITH(Hdf5Layout::parse("gyro=g,accel=a,quat=q,rate_hz=-5"), Contains("rate_hz \"-5\""));
}

TEST_CASE("hdf5: a missing dataset is named with its layout key and the datasets the file has", "[hdf5]") {
  const fs::path h5 = kBroad / "09_undisturbed_fast_rotation_with_breaks_B.hdf5";
  Hdf5Layout layout;
  layout.gyro = "imu_gyro";
  try {
    read_hdf5_recording(h5, layout);
    FAIL("expected a RecordingError");
  } catch (const RecordingError& e) {
    const std::string what = e.what();
    CHECK_THAT(what, Contains(h5.string() + ": no dataset \"imu_gyro\" (layout gyro=)"));
    CHECK_THAT(what, Contains("imu_acc, imu_gyr, imu_mag, movement, opt_pos, opt_quat"));
    CHECK(e.report().source == h5.string());
  }
  layout = Hdf5Layout::parse("gyro=imu_gyr,accel=imu_acc,quat=opt_quat,movement=moves,rate=sampling_rate");
  CHECK_THROWS_WITH(read_hdf5_recording(h5, layout), Contains("no dataset \"moves\" (layout movement=)"));
  layout = Hdf5Layout::parse("gyro=imu_gyr,accel=imu_acc,quat=/no/such/quat,rate=sampling_rate");
  CHECK_THROWS_WITH(read_hdf5_recording(h5, layout), Contains("no dataset \"/no/such/quat\" (layout quat=)"));
  CHECK(open_hdf5_objects() == 0);

  // Without pos and movement the same file reads, with p_OM_O = 0 and no movement flags.
  layout = Hdf5Layout::parse("gyro=imu_gyr,accel=imu_acc,quat=opt_quat,rate=sampling_rate");
  const Hdf5Recording rec = read_hdf5_recording(h5, layout);
  CHECK(rec.ots.size() == 53711 - 701);
  CHECK(rec.ots.front().p_OM_O == Vec3::Zero());
  CHECK(rec.ots_report.source == h5.string() + ":opt_quat");
  CHECK(rec.movement.empty());
  CHECK(rec.movement_t_ns.empty());
}

TEST_CASE("hdf5: a written file with a NaN IMU row and bad quaternions counts each row", "[hdf5]") {
  const otsimu::testing::TempDir dir("hdf5");
  Rows r(10);
  r.gyro[3 * 3 + 1] = kNaN;                      // row 3: IMU non_finite
  r.accel[7 * 3 + 2] = std::numeric_limits<double>::infinity();  // row 7: IMU non_finite
  const Quat q5 = r.expected_quat(5);
  r.set_quat(5, 1.1 * q5.w(), 1.1 * q5.x(), 1.1 * q5.y(), 1.1 * q5.z());  // non_unit_rotation
  const Quat q6 = r.expected_quat(6);
  const double s6 = 1.0 + 1e-4;  // within the 1e-3 tolerance: normalised and noted
  r.set_quat(6, s6 * q6.w(), s6 * q6.x(), s6 * q6.y(), s6 * q6.z());
  r.set_quat(2, kNaN, kNaN, kNaN, kNaN);  // occlusion
  r.set_quat(4, kNaN, kNaN, kNaN, kNaN);  // occlusion
  r.pos[8 * 3] = kNaN;                    // a seen quaternion with a NaN position: non_finite
  const Hdf5Recording rec = read_hdf5_recording(write_rows(dir, "damaged.h5", r));
  CHECK(open_hdf5_objects() == 0);

  CHECK(rec.rate_hz == 100.0);
  REQUIRE(rec.imu.size() == 8);
  CHECK(rec.imu_report.data_rows == 10);
  CHECK(rec.imu_report.issue(RowIssue::non_finite).count == 2);
  CHECK(rec.imu_report.issue(RowIssue::non_finite).first_lines == std::vector<std::size_t>{3, 7});
  CHECK(rec.imu[3].t_ns == 40'000'000);  // row 3 left out
  CHECK(rec.imu[3].gyro_rad_s.x() == Approx(0.04));
  CHECK(rec.imu_report.max_spacing_ns == 20'000'000);

  CHECK(rec.ots_lost == 2);
  CHECK(rec.ots_report.lines == 10);
  CHECK(rec.ots_report.data_rows == 8);
  CHECK(rec.ots_report.accepted_rows == 6);
  CHECK(rec.ots_report.issue(RowIssue::non_unit_rotation).first_lines == std::vector<std::size_t>{5});
  CHECK(rec.ots_report.issue(RowIssue::non_finite).first_lines == std::vector<std::size_t>{8});
  CHECK(rec.ots_report.rotations_normalised.first_lines == std::vector<std::size_t>{6});
  CHECK(rec.ots_report.max_rotation_defect == Approx(1e-4).epsilon(1e-6));
  std::vector<TimeNs> t;
  for (const OtsSample& s : rec.ots) t.push_back(s.t_ns / 10'000'000);
  CHECK(t == std::vector<TimeNs>{0, 1, 3, 6, 7, 9});
  CHECK(rec.ots[3].q_OM.norm() == Approx(1.0).epsilon(1e-15));
  CHECK(rec.ots[3].q_OM.angularDistance(q6) < 1e-12);
  CHECK(rec.ots[2].q_OM.angularDistance(r.expected_quat(3)) < 1e-12);
  CHECK((rec.ots[2].p_OM_O - Vec3(0.3, 0.0, 1.0)).norm() < 1e-15);
  CHECK(rec.movement == r.movement);
  CHECK(rec.movement_t_ns[9] == 90'000'000);

  // The same rows in [x y z w] order, read with quat=opt_quat:xyzw.
  Rows xyzw(4);
  for (std::size_t i = 0; i < 4; ++i) {
    const Quat q = xyzw.expected_quat(i);
    xyzw.set_quat(i, q.x(), q.y(), q.z(), q.w());
  }
  const Hdf5Recording rx =
      read_hdf5_recording(write_rows(dir, "xyzw.h5", xyzw), Hdf5Layout::parse("gyro=imu_gyr,accel=imu_acc,quat=opt_quat:xyzw,"
                                                                              "pos=opt_pos,rate=sampling_rate"));
  REQUIRE(rx.ots.size() == 4);
  CHECK(rx.ots[3].q_OM.angularDistance(xyzw.expected_quat(3)) < 1e-12);
}

TEST_CASE("hdf5: wrong shapes and mismatched lengths are refused with the dataset named", "[hdf5]") {
  const otsimu::testing::TempDir dir("hdf5");
  const Rows r(6);
  const auto write_with = [&](const std::string& name, const std::string& replaced, auto&& write_replacement) {
    const fs::path path = dir.path / name;
    H5Out out(path);
    if (replaced != "imu_gyr") out.doubles("imu_gyr", r.n, 3, r.gyro);
    if (replaced != "imu_acc") out.doubles("imu_acc", r.n, 3, r.accel);
    if (replaced != "opt_quat") out.doubles("opt_quat", r.n, 4, r.quat);
    if (replaced != "opt_pos") out.doubles("opt_pos", r.n, 3, r.pos);
    if (replaced != "movement") out.bytes("movement", r.movement);
    write_replacement(out);
    H5Out::attribute(out.id(), "sampling_rate", 100.0);
    return path;
  };

  // opt_quat N x 3 instead of N x 4.
  const fs::path quat3 = write_with("quat3.h5", "opt_quat", [&](H5Out& out) {
    out.doubles("opt_quat", r.n, 3, std::vector<double>(r.n * 3, 0.5));
  });
  CHECK_THROWS_AS(read_hdf5_recording(quat3), RecordingError);
  CHECK_THROWS_WITH(read_hdf5_recording(quat3),
                    Contains(quat3.string() + ": opt_quat: expected N x 4, got 6 x 3 (layout quat=)"));
  // Gyro stored 3 x N.
  const fs::path transposed = write_with("transposed.h5", "imu_gyr", [&](H5Out& out) {
    out.doubles("imu_gyr", 3, r.n, r.gyro);
  });
  CHECK_THROWS_WITH(read_hdf5_recording(transposed), Contains("imu_gyr: expected N x 3, got 3 x 6 (transposed?)"));
  // A vector where N x 3 belongs, and a matrix where a vector belongs.
  const fs::path vector_acc = write_with("vector_acc.h5", "imu_acc", [&](H5Out& out) {
    out.doubles("imu_acc", r.n, 0, std::vector<double>(r.n, 1.0));
  });
  CHECK_THROWS_WITH(read_hdf5_recording(vector_acc), Contains("imu_acc: expected N x 3, got 6 (layout accel=)"));
  const fs::path matrix_movement = write_with("matrix_movement.h5", "movement", [&](H5Out& out) {
    out.doubles("movement", r.n, 2, std::vector<double>(r.n * 2, 1.0));
  });
  CHECK_THROWS_WITH(read_hdf5_recording(matrix_movement),
                    Contains("movement: expected N (or N x 1), got 6 x 2 (layout movement=)"));
  // A movement column N x 1 of doubles is fine.
  const fs::path column_movement = write_with("column_movement.h5", "movement", [&](H5Out& out) {
    out.doubles("movement", r.n, 1, {0, 0, 1, 1, 0, 1});
  });
  CHECK(read_hdf5_recording(column_movement).movement == std::vector<std::uint8_t>{0, 0, 1, 1, 0, 1});
  // Text where numbers belong.
  const fs::path text_gyro = write_with("text_gyro.h5", "imu_gyr", [&](H5Out& out) {
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, 4);
    const hsize_t dims[2] = {r.n, 3};
    const hid_t space = H5Screate_simple(2, dims, nullptr);
    const std::string text(r.n * 3 * 4, 'a');
    const hid_t ds = H5Dcreate2(out.id(), "imu_gyr", type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    REQUIRE(H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data()) >= 0);
    H5Dclose(ds);
    H5Sclose(space);
    H5Tclose(type);
  });
  CHECK_THROWS_WITH(read_hdf5_recording(text_gyro), Contains("imu_gyr (layout gyro=): expected numbers, got string data"));
  // A group where a dataset belongs.
  const fs::path group_pos = write_with("group_pos.h5", "opt_pos", [&](H5Out& out) {
    H5Gclose(H5Gcreate2(out.id(), "opt_pos", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  });
  CHECK_THROWS_WITH(read_hdf5_recording(group_pos), Contains("dataset \"opt_pos\" (layout pos=) is not a dataset"));
  // Mismatched lengths.
  const fs::path short_acc = write_with("short_acc.h5", "imu_acc", [&](H5Out& out) {
    out.doubles("imu_acc", r.n - 1, 3, std::vector<double>((r.n - 1) * 3, 1.0));
  });
  CHECK_THROWS_WITH(read_hdf5_recording(short_acc),
                    Contains("datasets of different lengths: imu_gyr (gyro=) 6 rows, imu_acc (accel=) 5 rows, "
                             "opt_quat (quat=) 6 rows"));
  CHECK(open_hdf5_objects() == 0);
}

TEST_CASE("hdf5: the sampling rate comes from the root or the gyro dataset or the caller", "[hdf5]") {
  const otsimu::testing::TempDir dir("hdf5");
  const Rows r(5);
  const fs::path no_rate = write_rows(dir, "no_rate.h5", r, 0.0);
  CHECK_THROWS_AS(read_hdf5_recording(no_rate), RecordingError);
  CHECK_THROWS_WITH(read_hdf5_recording(no_rate),
                    Contains("no sampling rate: attribute \"sampling_rate\" (layout rate=) is neither on the root group"));
  CHECK_THROWS_WITH(read_hdf5_recording(no_rate), Contains("give the rate with rate_hz="));

  Hdf5Layout given;
  given.rate_hz = 250.0;
  const Hdf5Recording at250 = read_hdf5_recording(no_rate, given);
  CHECK(at250.rate_hz == 250.0);
  CHECK(at250.imu[4].t_ns == 16'000'000);
  given = Hdf5Layout::parse("gyro=imu_gyr,accel=imu_acc,quat=opt_quat,rate_hz=50");
  CHECK(read_hdf5_recording(no_rate, given).imu[1].t_ns == 20'000'000);
  CHECK_THROWS_WITH(read_hdf5_recording(no_rate, Hdf5Layout::parse("gyro=imu_gyr,accel=imu_acc,quat=opt_quat")),
                    Contains("the layout names no rate attribute (rate=) and gives no rate (rate_hz=)"));
  given.rate_hz = -1;
  CHECK_THROWS_AS(read_hdf5_recording(no_rate, given), std::invalid_argument);

  // The rate as an attribute of the gyro dataset; the caller's rate wins over the file's.
  const fs::path on_gyro = dir.path / "on_gyro.h5";
  {
    H5Out out(on_gyro);
    out.doubles("imu_gyr", r.n, 3, r.gyro);
    out.doubles("imu_acc", r.n, 3, r.accel);
    out.doubles("opt_quat", r.n, 4, r.quat);
    out.dataset_attribute("imu_gyr", "sampling_rate", 200.0);
  }
  const Hdf5Layout no_extras = Hdf5Layout::parse("gyro=imu_gyr,accel=imu_acc,quat=opt_quat,rate=sampling_rate");
  CHECK(read_hdf5_recording(on_gyro, no_extras).rate_hz == 200.0);
  CHECK(read_hdf5_recording(on_gyro, no_extras).imu[2].t_ns == 10'000'000);
  Hdf5Layout override_rate = no_extras;
  override_rate.rate_hz = 400;
  CHECK(read_hdf5_recording(on_gyro, override_rate).imu[2].t_ns == 5'000'000);

  // A rate of zero or below in the file.
  for (double bad : {0.0, -285.714, kNaN}) {
    INFO(bad);
    const fs::path p = write_rows(dir, "bad_rate.h5", r, 1.0);
    {
      const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
      const hid_t a = H5Aopen(f, "sampling_rate", H5P_DEFAULT);
      H5Awrite(a, H5T_NATIVE_DOUBLE, &bad);
      H5Aclose(a);
      H5Fclose(f);
    }
    CHECK_THROWS_WITH(read_hdf5_recording(p), Contains("Hz is not a rate in (0, 1e9] Hz; give the rate with rate_hz="));
  }
  CHECK(open_hdf5_objects() == 0);
}

TEST_CASE("hdf5: files that are not usable recordings are refused with the reason", "[hdf5]") {
  const otsimu::testing::TempDir dir("hdf5");
  H5E_auto2_t func_before = nullptr;
  void* data_before = nullptr;
  H5Eget_auto2(H5E_DEFAULT, &func_before, &data_before);

  const fs::path missing = dir.path / "missing.h5";
  CHECK_THROWS_WITH(read_hdf5_recording(missing), Contains(missing.string() + ": cannot open for reading"));
  CHECK_THROWS_WITH(read_hdf5_recording(dir.path), Contains("not a regular file"));
  CHECK_THROWS_WITH(read_hdf5_recording("/dev/zero"), Contains("/dev/zero: cannot open: not a regular file"));
  const fs::path text = dir.write("imu.csv", "t,gx,gy,gz\n0,1,2,3\n");
  CHECK_THROWS_WITH(read_hdf5_recording(text), Contains(text.string() + ": not an HDF5 file"));
  // Larger than 2 GiB (sparse: no disk space used).
  const fs::path huge = dir.path / "huge.h5";
  std::ofstream(huge).put('x');
  fs::resize_file(huge, kHdf5MaxFileBytes + 1);
  CHECK_THROWS_WITH(read_hdf5_recording(huge), Contains("refused: 2147483649 bytes, larger than the 2 GiB"));
  // A BROAD file cut in half (in the temporary folder).
  const fs::path cut = dir.path / "cut.hdf5";
  {
    std::ifstream in(kBroad / "03_undisturbed_slow_rotation_C.hdf5", std::ios::binary);
    std::string half(2'000'000, '\0');
    in.read(half.data(), static_cast<std::streamsize>(half.size()));
    std::ofstream(cut, std::ios::binary) << half;
  }
  CHECK_THROWS_WITH(read_hdf5_recording(cut), Contains(cut.string() + ": cannot open as HDF5 (damaged"));

  // Bad rows dominate: 6 of 10 IMU rows NaN.
  Rows mostly_bad(10);
  for (std::size_t i = 0; i < 6; ++i) mostly_bad.accel[3 * i] = kNaN;
  const fs::path bad = write_rows(dir, "mostly_bad.h5", mostly_bad);
  try {
    read_hdf5_recording(bad);
    FAIL("expected a RecordingError");
  } catch (const RecordingError& e) {
    CHECK_THAT(std::string(e.what()), Contains(bad.string() + ":imu_gyr+imu_acc: rejected: 6 of 10 data rows are bad"));
    CHECK_THAT(std::string(e.what()), Contains("non_finite: 6 (lines 0, 1, 2, 3, 4, 5)"));
    CHECK(e.report().issue(RowIssue::non_finite).count == 6);
  }
  ReadOptions lenient;
  lenient.max_bad_fraction = 0.7;
  CHECK(read_hdf5_recording(bad, Hdf5Layout::broad(), lenient).imu.size() == 4);

  // Occlusion does not count as bad: 9 of 10 optical rows NaN still read; all 10 do not.
  Rows occluded(10);
  for (std::size_t i = 0; i < 9; ++i) occluded.set_quat(i, kNaN, kNaN, kNaN, kNaN);
  const Hdf5Recording mostly_lost = read_hdf5_recording(write_rows(dir, "mostly_lost.h5", occluded));
  CHECK(mostly_lost.ots.size() == 1);
  CHECK(mostly_lost.ots_lost == 9);
  occluded.set_quat(9, kNaN, 0, 0, 0);
  CHECK_THROWS_WITH(read_hdf5_recording(write_rows(dir, "all_lost.h5", occluded)),
                    Contains(":opt_quat+opt_pos: rejected: the marker is never seen"));

  // Layout and options the caller got wrong.
  Hdf5Layout no_quat;
  no_quat.quat.clear();
  CHECK_THROWS_AS(read_hdf5_recording(bad, no_quat), std::invalid_argument);
  ReadOptions wrong;
  wrong.max_bad_fraction = 2;
  CHECK_THROWS_AS(read_hdf5_recording(bad, Hdf5Layout::broad(), wrong), std::invalid_argument);

  // HDF5's error printing is restored and nothing is left open.
  H5E_auto2_t func_after = nullptr;
  void* data_after = nullptr;
  H5Eget_auto2(H5E_DEFAULT, &func_after, &data_after);
  CHECK(func_after == func_before);
  CHECK(data_after == data_before);
  CHECK(open_hdf5_objects() == 0);
}

TEST_CASE("hdf5: datasets whose data lie outside the file are refused", "[hdf5]") {
  const otsimu::testing::TempDir dir("hdf5");
  const Rows r(4);
  // imu_gyr as an external link into another HDF5 file.
  const fs::path other = write_rows(dir, "other.h5", r);
  const fs::path linked = dir.path / "linked.h5";
  {
    H5Out out(linked);
    REQUIRE(H5Lcreate_external(other.c_str(), "imu_gyr", out.id(), "imu_gyr", H5P_DEFAULT, H5P_DEFAULT) >= 0);
    out.doubles("imu_acc", r.n, 3, r.accel);
    out.doubles("opt_quat", r.n, 4, r.quat);
    out.doubles("opt_pos", r.n, 3, r.pos);
    out.bytes("movement", r.movement);
    H5Out::attribute(out.id(), "sampling_rate", 100.0);
  }
  CHECK_THROWS_WITH(read_hdf5_recording(linked), Contains("dataset \"imu_gyr\" (layout gyro=) is an external link"));

  // opt_pos with its raw data in a file beside it (HDF5 "external storage").
  const fs::path raw = dir.path / "pos.bin";
  {
    std::ofstream out(raw, std::ios::binary);
    out.write(reinterpret_cast<const char*>(r.pos.data()), static_cast<std::streamsize>(r.pos.size() * sizeof(double)));
  }
  const fs::path external = dir.path / "external.h5";
  {
    H5Out out(external);
    out.doubles("imu_gyr", r.n, 3, r.gyro);
    out.doubles("imu_acc", r.n, 3, r.accel);
    out.doubles("opt_quat", r.n, 4, r.quat);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    REQUIRE(H5Pset_external(dcpl, raw.c_str(), 0, r.pos.size() * sizeof(double)) >= 0);
    out.doubles("opt_pos", r.n, 3, r.pos, dcpl);
    H5Pclose(dcpl);
    out.bytes("movement", r.movement);
    H5Out::attribute(out.id(), "sampling_rate", 100.0);
  }
  CHECK_THROWS_WITH(read_hdf5_recording(external), Contains("opt_pos (layout pos=): its data is stored in external files"));
  CHECK(open_hdf5_objects() == 0);
}
