#include "bench/io/hdf5_recording.hpp"
#include "bench/io/recording_text.hpp"

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>

namespace otsimu::recording {
namespace {

namespace fs = std::filesystem;

using detail::shortest;
using detail::valid_rate;

// ---- HDF5 handles and library state ---------------------------------------------------------

// One HDF5 identifier with the function that closes it; closed when the wrapper goes.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer close) : id_(id), close_(close) {}
  ~Handle() { reset(); }
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)), close_(o.close_) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, H5I_INVALID_HID);
      close_ = o.close_;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset() {
    if (id_ >= 0 && close_ != nullptr) close_(id_);
    id_ = H5I_INVALID_HID;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer close_ = nullptr;
};

// The HDF5 library is not assumed thread safe (Debian's serial build is not), and the settings
// below are process wide: one read at a time.
std::mutex& hdf5_mutex() {
  static std::mutex m;
  return m;
}

// While alive: HDF5 prints no error stack to stderr (the reader reports errors itself) and loads
// no filter plugins (a file must not choose code to run). The previous settings come back after.
class QuietLibrary {
 public:
  QuietLibrary() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    have_plugins_ = H5PLget_loading_state(&plugins_) >= 0;
    H5PLset_loading_state(0);
  }
  ~QuietLibrary() {
    if (have_plugins_) H5PLset_loading_state(plugins_);
    H5Eset_auto2(H5E_DEFAULT, func_, data_);
  }
  QuietLibrary(const QuietLibrary&) = delete;
  QuietLibrary& operator=(const QuietLibrary&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
  unsigned plugins_ = 0;
  bool have_plugins_ = false;
};

// External links lead into other files: refused, remembering the target for the message.
struct ElinkRefusal {
  bool refused = false;
  std::string target;
};

herr_t refuse_external_link(const char* /*parent_file*/, const char* /*parent_group*/, const char* child_file,
                            const char* child_object, unsigned* /*acc_flags*/, hid_t /*fapl*/, void* op_data) {
  auto* r = static_cast<ElinkRefusal*>(op_data);
  r->refused = true;
  r->target = std::string(child_file ? child_file : "?") + ":" + (child_object ? child_object : "?");
  return -1;
}

// ---- the file -------------------------------------------------------------------------------

// Everything one read needs: the file, its name, and errors that name both.
class File {
 public:
  explicit File(const fs::path& path) : path_(path), name_(path.string()) {}

  const std::string& name() const { return name_; }

  [[noreturn]] void fail(const std::string& what) const {
    ReadReport r;
    r.source = name_;
    throw RecordingError(name_ + ": " + what, r);
  }

  void open() {
    std::error_code ec;
    const fs::file_status st = fs::status(path_, ec);
    if (ec || !fs::exists(st)) fail("cannot open for reading: no such file");
    if (!fs::is_regular_file(st)) fail("cannot open: not a regular file");
    const std::uintmax_t size = fs::file_size(path_, ec);
    if (ec) fail("cannot open: size unknown (" + ec.message() + ")");
    if (size > kHdf5MaxFileBytes) {
      fail("refused: " + std::to_string(size) + " bytes, larger than the " +
           std::to_string(kHdf5MaxFileBytes >> 30) + " GiB a recording may have");
    }
    if (!std::ifstream(path_, std::ios::binary)) fail("cannot open for reading");

    Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    if (!fapl.valid()) fail("cannot open: HDF5 property list");
    // Closing the file also closes anything still open in it (the handles here close first).
    H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
    file_ = Handle(H5Fopen(name_.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose);
    if (!file_.valid()) {
#if H5_VERSION_GE(1, 12, 0)
      const htri_t is_hdf5 = H5Fis_accessible(name_.c_str(), H5P_DEFAULT);
#else
      const htri_t is_hdf5 = H5Fis_hdf5(name_.c_str());
#endif
      if (is_hdf5 == 0) fail("not an HDF5 file (no HDF5 signature)");
      fail("cannot open as HDF5 (damaged or unsupported file)");
    }
    access_ = Handle(H5Pcreate(H5P_DATASET_ACCESS), H5Pclose);
    links_ = Handle(H5Pcreate(H5P_LINK_ACCESS), H5Pclose);
    if (!access_.valid() || !links_.valid() || H5Pset_elink_cb(access_.get(), refuse_external_link, &elink_) < 0 ||
        H5Pset_elink_cb(links_.get(), refuse_external_link, &elink_) < 0) {
      fail("cannot set up HDF5 dataset access");
    }
  }

  hid_t id() const { return file_.get(); }

  // The names of the datasets in the file (hard links only, depth first), at most `limit`.
  std::vector<std::string> dataset_names(std::size_t limit = 40) const {
    struct Visit {
      std::vector<std::string> names;
      std::size_t limit;
      std::size_t links = 0;
    } v{{}, limit};
    const auto cb = [](hid_t group, const char* name, const H5L_info_t* info, void* data) -> herr_t {
      auto* vis = static_cast<Visit*>(data);
      if (++vis->links > 100000) return 1;  // stop: a hostile file may hold any number of links
      if (info->type != H5L_TYPE_HARD) return 0;
      const Handle obj(H5Oopen(group, name, H5P_DEFAULT), H5Oclose);
      if (obj.valid() && H5Iget_type(obj.get()) == H5I_DATASET) vis->names.emplace_back(name);
      return vis->names.size() >= vis->limit ? 1 : 0;
    };
    H5Lvisit(file_.get(), H5_INDEX_NAME, H5_ITER_INC, cb, &v);
    return v.names;
  }

  // The attribute names of an object, at most `limit`.
  static std::vector<std::string> attribute_names(hid_t obj, std::size_t limit = 20) {
    struct Visit {
      std::vector<std::string> names;
      std::size_t limit;
    } v{{}, limit};
    const auto cb = [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
      auto* vis = static_cast<Visit*>(data);
      vis->names.emplace_back(name);
      return vis->names.size() >= vis->limit ? 1 : 0;
    };
    hsize_t idx = 0;
    H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, &idx, cb, &v);
    return v.names;
  }

  // Whether `path` names a link in the file (each component checked, as H5Lexists needs).
  bool link_exists(const std::string& path) const {
    std::size_t pos = 0;
    while (pos <= path.size()) {
      const std::size_t slash = path.find('/', pos);
      const std::size_t end = slash == std::string::npos ? path.size() : slash;
      if (end > pos) {
        const std::string prefix = path.substr(0, end);
        if (H5Lexists(file_.get(), prefix.c_str(), links_.get()) <= 0) return false;
      }
      if (slash == std::string::npos) break;
      pos = slash + 1;
    }
    return true;
  }

  Handle open_dataset(const std::string& name, std::string_view key) {
    elink_ = {};
    Handle ds(H5Dopen2(file_.get(), name.c_str(), access_.get()), H5Dclose);
    if (ds.valid()) return ds;
    const std::string what = "dataset \"" + name + "\" (layout " + std::string(key) + "=)";
    if (elink_.refused) fail(what + " is an external link to " + elink_.target + ": refused (data must be in the file)");
    if (link_exists(name)) fail(what + " is not a dataset");
    std::string msg = "no " + what + "; the file has ";
    const std::vector<std::string> names = dataset_names();
    if (names.empty()) {
      msg += "no datasets";
    } else {
      msg += "the datasets ";
      for (std::size_t i = 0; i < names.size(); ++i) msg += (i ? ", " : "") + names[i];
    }
    fail(msg);
  }

 private:
  fs::path path_;
  std::string name_;
  Handle file_;
  Handle access_;  // dataset access: external links refused
  Handle links_;   // link access: the same
  ElinkRefusal elink_;
};

// ---- datasets -------------------------------------------------------------------------------

std::string shape_text(const std::vector<hsize_t>& dims) {
  if (dims.empty()) return "a scalar";
  std::string s;
  for (std::size_t i = 0; i < dims.size(); ++i) s += (i ? " x " : "") + std::to_string(dims[i]);
  return s;
}

std::string_view class_text(H5T_class_t c) {
  switch (c) {
    case H5T_INTEGER: return "integer";
    case H5T_FLOAT: return "floating point";
    case H5T_STRING: return "string";
    case H5T_BITFIELD: return "bitfield";
    case H5T_OPAQUE: return "opaque";
    case H5T_COMPOUND: return "compound";
    case H5T_REFERENCE: return "reference";
    case H5T_ENUM: return "enum";
    case H5T_VLEN: return "variable length";
    case H5T_ARRAY: return "array";
    default: return "unknown";
  }
}

// An open dataset with its shape checked: rows x cols (cols = 0: a vector of N, or N x 1).
struct Dataset {
  std::string name;
  std::string key;
  Handle ds, type, space;
  H5T_class_t type_class = H5T_NO_CLASS;
  std::vector<hsize_t> dims;
  std::size_t rows = 0;
  std::size_t cols = 0;  // 0 for a rank-1 dataset
};

Dataset open_checked(File& f, const std::string& name, std::string_view key, std::size_t cols, bool flags) {
  Dataset d;
  d.name = name;
  d.key = std::string(key);
  d.ds = f.open_dataset(name, key);
  const std::string what = name + " (layout " + d.key + "=)";

  const Handle dcpl(H5Dget_create_plist(d.ds.get()), H5Pclose);
  if (!dcpl.valid()) f.fail(what + ": cannot read its creation properties");
  if (H5Pget_layout(dcpl.get()) == H5D_VIRTUAL) f.fail(what + ": a virtual dataset (data in other files): refused");
  if (H5Pget_external_count(dcpl.get()) != 0) {
    f.fail(what + ": its data is stored in external files: refused (data must be in the file)");
  }

  d.type = Handle(H5Dget_type(d.ds.get()), H5Tclose);
  d.type_class = d.type.valid() ? H5Tget_class(d.type.get()) : H5T_NO_CLASS;
  const bool numeric = d.type_class == H5T_FLOAT || d.type_class == H5T_INTEGER ||
                       (flags && d.type_class == H5T_ENUM);
  if (!numeric) {
    f.fail(what + ": expected numbers, got " + std::string(class_text(d.type_class)) + " data");
  }

  d.space = Handle(H5Dget_space(d.ds.get()), H5Sclose);
  if (!d.space.valid()) f.fail(what + ": cannot read its shape");
  const H5S_class_t sc = H5Sget_simple_extent_type(d.space.get());
  const int rank = sc == H5S_SIMPLE ? H5Sget_simple_extent_ndims(d.space.get()) : 0;
  if (rank < 0 || rank > 32) f.fail(what + ": cannot read its shape");
  d.dims.assign(static_cast<std::size_t>(rank), 0);
  if (rank > 0) H5Sget_simple_extent_dims(d.space.get(), d.dims.data(), nullptr);

  const std::string expected = cols ? "N x " + std::to_string(cols) : std::string("N (or N x 1)");
  const bool ok = cols ? (rank == 2 && d.dims[1] == cols) : (rank == 1 || (rank == 2 && d.dims[1] == 1));
  if (!ok) {
    std::string got = sc == H5S_NULL ? "an empty dataspace" : shape_text(d.dims);
    if (cols && rank == 2 && d.dims[0] == cols) got += " (transposed?)";
    f.fail(name + ": expected " + expected + ", got " + got + " (layout " + d.key + "=)");
  }
  if (d.dims[0] > kHdf5MaxRows) {
    f.fail(what + ": " + std::to_string(d.dims[0]) + " rows, more than the " + std::to_string(kHdf5MaxRows) +
           " this reader accepts");
  }
  d.rows = static_cast<std::size_t>(d.dims[0]);
  d.cols = cols;
  return d;
}

// Sequential row access in blocks, converted to double by HDF5 (bounded memory).
class RowReader {
 public:
  static constexpr std::size_t kBlockRows = std::size_t{1} << 15;

  RowReader(const File& f, const Dataset& d) : file_(f), d_(d), width_(d.cols ? d.cols : 1) {}

  // Row i (requested in increasing order): d.cols values (one for a vector).
  const double* row(std::size_t i) {
    if (i < start_ || i >= start_ + count_) load(i);
    return buf_.data() + (i - start_) * width_;
  }

 private:
  void load(std::size_t i) {
    start_ = i;
    count_ = std::min(kBlockRows, d_.rows - i);
    buf_.resize(count_ * width_);
    std::array<hsize_t, 2> off{static_cast<hsize_t>(start_), 0};
    std::array<hsize_t, 2> cnt{static_cast<hsize_t>(count_), d_.dims.size() > 1 ? d_.dims[1] : 1};
    const int rank = static_cast<int>(d_.dims.size());
    const Handle file_space(H5Scopy(d_.space.get()), H5Sclose);
    const Handle mem_space(H5Screate_simple(rank, cnt.data(), nullptr), H5Sclose);
    if (!file_space.valid() || !mem_space.valid() ||
        H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, off.data(), nullptr, cnt.data(), nullptr) < 0 ||
        H5Dread(d_.ds.get(), H5T_NATIVE_DOUBLE, mem_space.get(), file_space.get(), H5P_DEFAULT, buf_.data()) < 0) {
      file_.fail(d_.name + ": cannot read rows " + std::to_string(start_) + " to " +
                 std::to_string(start_ + count_ - 1) + " (damaged file or unavailable compression filter)");
    }
  }

  const File& file_;
  const Dataset& d_;
  std::size_t width_;
  std::vector<double> buf_;
  std::size_t start_ = 0, count_ = 0;
};

// Movement flags: nonzero -> 1. Enums (BROAD's FALSE/TRUE over int8) are read as their integer
// values; HDF5 converts numbers but not enums to double.
std::vector<std::uint8_t> read_flags(const File& f, const Dataset& d) {
  std::vector<std::uint8_t> out(d.rows, 0);
  if (d.rows == 0) return out;
  if (d.type_class != H5T_ENUM) {
    RowReader r(f, d);
    for (std::size_t i = 0; i < d.rows; ++i) {
      const double v = *r.row(i);
      out[i] = (v != 0.0 && !std::isnan(v)) ? 1 : 0;
    }
    return out;
  }
  const Handle mem_type(H5Tget_native_type(d.type.get(), H5T_DIR_ASCEND), H5Tclose);
  const Handle base(mem_type.valid() ? H5Tget_super(mem_type.get()) : H5I_INVALID_HID, H5Tclose);
  const std::size_t size = mem_type.valid() ? H5Tget_size(mem_type.get()) : 0;
  if (!base.valid() || size == 0 || size > 8) f.fail(d.name + ": cannot read its enum values");
  std::vector<unsigned char> bytes(d.rows * size);
  if (H5Dread(d.ds.get(), mem_type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()) < 0) {
    f.fail(d.name + ": cannot read its values (damaged file)");
  }
  for (std::size_t i = 0; i < d.rows; ++i) {
    const unsigned char* b = bytes.data() + i * size;
    bool nonzero = false;
    switch (size) {  // the native integer of that size (sign does not matter for "nonzero")
      case 1: nonzero = b[0] != 0; break;
      case 2: { std::uint16_t v; std::memcpy(&v, b, 2); nonzero = v != 0; break; }
      case 4: { std::uint32_t v; std::memcpy(&v, b, 4); nonzero = v != 0; break; }
      case 8: { std::uint64_t v; std::memcpy(&v, b, 8); nonzero = v != 0; break; }
      default: f.fail(d.name + ": enum values of " + std::to_string(size) + " bytes are not supported");
    }
    out[i] = nonzero ? 1 : 0;
  }
  return out;
}

// The rate attribute: on the root group, else on the gyro dataset.
double read_rate(const File& f, const Hdf5Layout& layout, const Dataset& gyro) {
  if (layout.rate_hz != 0.0) {
    if (!valid_rate(layout.rate_hz)) {
      throw std::invalid_argument("read_hdf5_recording(" + f.name() + "): rate_hz = " + shortest(layout.rate_hz) +
                                  " is not a rate in (0, 1e9] Hz");
    }
    return layout.rate_hz;
  }
  if (layout.rate.empty()) {
    f.fail("no sampling rate: the layout names no rate attribute (rate=) and gives no rate (rate_hz=)");
  }
  hid_t owner = H5I_INVALID_HID;
  std::string where;
  if (H5Aexists(f.id(), layout.rate.c_str()) > 0) {
    owner = f.id();
    where = "the root group";
  } else if (H5Aexists(gyro.ds.get(), layout.rate.c_str()) > 0) {
    owner = gyro.ds.get();
    where = "dataset " + gyro.name;
  } else {
    std::string msg = "no sampling rate: attribute \"" + layout.rate + "\" (layout rate=) is neither on the root group";
    const std::vector<std::string> root = File::attribute_names(f.id());
    if (!root.empty()) {
      msg += " (which has ";
      for (std::size_t i = 0; i < root.size(); ++i) msg += (i ? ", " : "") + root[i];
      msg += ")";
    }
    msg += " nor on dataset " + gyro.name + "; name the attribute with rate=, or give the rate with rate_hz=";
    f.fail(msg);
  }
  const std::string what = "rate attribute \"" + layout.rate + "\" on " + where + " (layout rate=)";
  const Handle attr(H5Aopen(owner, layout.rate.c_str(), H5P_DEFAULT), H5Aclose);
  if (!attr.valid()) f.fail("cannot open " + what);
  const Handle type(H5Aget_type(attr.get()), H5Tclose);
  const H5T_class_t tc = type.valid() ? H5Tget_class(type.get()) : H5T_NO_CLASS;
  if (tc != H5T_FLOAT && tc != H5T_INTEGER) {
    f.fail(what + ": expected a number, got " + std::string(class_text(tc)) + "; give the rate with rate_hz=");
  }
  const Handle space(H5Aget_space(attr.get()), H5Sclose);
  if (!space.valid() || H5Sget_simple_extent_npoints(space.get()) != 1) {
    f.fail(what + ": expected one number; give the rate with rate_hz=");
  }
  double hz = 0;
  if (H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &hz) < 0) f.fail("cannot read " + what);
  if (!valid_rate(hz)) {
    f.fail(what + " = " + shortest(hz) + " Hz is not a rate in (0, 1e9] Hz; give the rate with rate_hz=");
  }
  return hz;
}

// ---- row bookkeeping (as recording_io's, with 0-based row indices) ----------------------------

class Tally {
 public:
  Tally(std::string source, std::size_t rows, const ReadOptions& options) : options_(options) {
    report_.source = std::move(source);
    report_.lines = rows;
  }
  void data_row() { ++report_.data_rows; }
  void skip(RowIssue kind, std::size_t row) {
    IssueCount& ic = report_.issues[static_cast<std::size_t>(kind)];
    ++ic.count;
    if (ic.first_lines.size() < options_.lines_kept) ic.first_lines.push_back(row);
  }
  void accept(TimeNs t, std::size_t row, double rotation_defect = 0.0) {
    ++report_.accepted_rows;
    if (have_last_) spacings_.push_back(t - last_t_);
    have_last_ = true;
    last_t_ = t;
    report_.max_rotation_defect = std::max(report_.max_rotation_defect, rotation_defect);
    if (rotation_defect > options_.normalise_note_tolerance) {
      ++report_.rotations_normalised.count;
      if (report_.rotations_normalised.first_lines.size() < options_.lines_kept)
        report_.rotations_normalised.first_lines.push_back(row);
    }
  }
  // Spacing statistics, then the rejection rule. `none_accepted` explains an empty stream.
  ReadReport finish(const std::string& none_accepted) {
    if (!spacings_.empty()) {
      auto mid = spacings_.begin() + static_cast<std::ptrdiff_t>(spacings_.size() / 2);
      std::nth_element(spacings_.begin(), mid, spacings_.end());
      report_.median_spacing_ns = *mid;
      report_.min_spacing_ns = *std::min_element(spacings_.begin(), spacings_.end());
      report_.max_spacing_ns = *std::max_element(spacings_.begin(), spacings_.end());
    }
    const std::size_t bad = report_.skipped_rows();
    const double fraction =
        report_.data_rows > 0 ? static_cast<double>(bad) / static_cast<double>(report_.data_rows) : 0.0;
    if (report_.accepted_rows == 0 || fraction > options_.max_bad_fraction) {
      std::ostringstream msg;
      msg << report_.source << ": rejected: ";
      if (report_.data_rows == 0) {
        msg << none_accepted;
      } else {
        msg << bad << " of " << report_.data_rows << " data rows are bad (" << 100.0 * fraction << " %, limit "
            << 100.0 * options_.max_bad_fraction << " %)";
        if (report_.accepted_rows == 0) msg << ", no row accepted";
      }
      const std::string s = report_.summary();
      if (!s.empty()) msg << "\n" << s << "\n(line numbers are 0-based row indices)";
      throw RecordingError(msg.str(), report_);
    }
    return report_;
  }

 private:
  ReadOptions options_;
  ReadReport report_;
  bool have_last_ = false;
  TimeNs last_t_ = 0;
  std::vector<TimeNs> spacings_;
};

void check_options(const std::string& file, const ReadOptions& o) {
  if (!(o.max_bad_fraction >= 0.0 && o.max_bad_fraction <= 1.0) || !(o.rotation_tolerance > 0.0) ||
      !(o.normalise_note_tolerance >= 0.0)) {
    std::ostringstream msg;
    msg << "read_hdf5_recording(" << file << "): ReadOptions out of range: max_bad_fraction = " << o.max_bad_fraction
        << " (needs 0..1), rotation_tolerance = " << o.rotation_tolerance
        << " (needs > 0), normalise_note_tolerance = " << o.normalise_note_tolerance << " (needs >= 0)";
    throw std::invalid_argument(msg.str());
  }
}

bool finite3(const double* v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

}  // namespace

// ---- the reader -------------------------------------------------------------------------------

Hdf5Recording read_hdf5_recording(const std::filesystem::path& file, const Hdf5Layout& layout,
                                  const ReadOptions& options) {
  check_options(file.string(), options);
  if (layout.gyro.empty() || layout.accel.empty() || layout.quat.empty()) {
    throw std::invalid_argument("read_hdf5_recording(" + file.string() + "): the layout needs gyro, accel and quat; got \"" +
                                layout.to_spec() + "\"");
  }

  const std::lock_guard<std::mutex> lock(hdf5_mutex());
  const QuietLibrary quiet;
  File f(file);
  f.open();

  const Dataset gyro = open_checked(f, layout.gyro, "gyro", 3, false);
  const Dataset accel = open_checked(f, layout.accel, "accel", 3, false);
  const Dataset quat = open_checked(f, layout.quat, "quat", 4, false);
  Dataset pos, movement;
  if (!layout.pos.empty()) pos = open_checked(f, layout.pos, "pos", 3, false);
  if (!layout.movement.empty()) movement = open_checked(f, layout.movement, "movement", 0, true);

  std::vector<const Dataset*> all{&gyro, &accel, &quat};
  if (!layout.pos.empty()) all.push_back(&pos);
  if (!layout.movement.empty()) all.push_back(&movement);
  const std::size_t n = gyro.rows;
  if (std::any_of(all.begin(), all.end(), [&](const Dataset* d) { return d->rows != n; })) {
    std::string msg = "datasets of different lengths:";
    for (std::size_t i = 0; i < all.size(); ++i) {
      msg += std::string(i ? "," : "") + " " + all[i]->name + " (" + all[i]->key + "=) " + std::to_string(all[i]->rows) +
             " rows";
    }
    f.fail(msg);
  }
  if (n == 0) f.fail("the datasets have no rows");

  Hdf5Recording rec;
  rec.rate_hz = read_rate(f, layout, gyro);
  const double ns_per_sample = 1e9 / rec.rate_hz;
  if (static_cast<double>(n - 1) * ns_per_sample > 9.0e18) {
    f.fail(std::to_string(n) + " rows at " + shortest(rec.rate_hz) + " Hz overflow int64 nanoseconds");
  }
  const auto t_of = [&](std::size_t i) {
    return static_cast<TimeNs>(std::llround(static_cast<double>(i) * 1e9 / rec.rate_hz));
  };

  // IMU.
  {
    Tally tally(f.name() + ":" + gyro.name + "+" + accel.name, n, options);
    RowReader g(f, gyro), a(f, accel);
    rec.imu.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      tally.data_row();
      const double* gv = g.row(i);
      const double* av = a.row(i);
      if (!finite3(gv) || !finite3(av)) {
        tally.skip(RowIssue::non_finite, i);
        continue;
      }
      ImuSample s;
      s.t_ns = t_of(i);
      s.imu = ImuId::I2;
      s.gyro_rad_s = Vec3(gv[0], gv[1], gv[2]);
      s.accel_m_s2 = Vec3(av[0], av[1], av[2]);
      rec.imu.push_back(s);
      tally.accept(s.t_ns, i);
    }
    rec.imu_report = tally.finish("no rows");
  }

  // Optical.
  {
    Tally tally(f.name() + ":" + quat.name + (layout.pos.empty() ? "" : "+" + pos.name), n, options);
    RowReader q(f, quat);
    std::optional<RowReader> p;
    if (!layout.pos.empty()) p.emplace(f, pos);
    rec.ots.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double* qv = q.row(i);
      if (std::isnan(qv[0]) || std::isnan(qv[1]) || std::isnan(qv[2]) || std::isnan(qv[3])) {
        ++rec.ots_lost;  // occlusion: the marker was not seen
        continue;
      }
      tally.data_row();
      const double* pv = p ? p->row(i) : nullptr;
      if (!std::isfinite(qv[0]) || !std::isfinite(qv[1]) || !std::isfinite(qv[2]) || !std::isfinite(qv[3]) ||
          (pv != nullptr && !finite3(pv))) {
        tally.skip(RowIssue::non_finite, i);
        continue;
      }
      const Quat raw = layout.quat_wxyz ? Quat(qv[0], qv[1], qv[2], qv[3]) : Quat(qv[3], qv[0], qv[1], qv[2]);
      const double norm = raw.norm();
      const double defect = std::abs(norm - 1.0);
      if (!(defect <= options.rotation_tolerance)) {
        tally.skip(RowIssue::non_unit_rotation, i);
        continue;
      }
      OtsSample s;
      s.t_ns = t_of(i);
      s.arrival_ns = s.t_ns;
      s.visible = true;
      s.spheres_seen = 0;
      s.q_OM = Quat(raw.w() / norm, raw.x() / norm, raw.y() / norm, raw.z() / norm);
      if (pv != nullptr) s.p_OM_O = Vec3(pv[0], pv[1], pv[2]);
      rec.ots.push_back(s);
      tally.accept(s.t_ns, i, defect);
    }
    rec.ots_report = tally.finish("the marker is never seen (every one of the " + std::to_string(n) +
                                  " quaternion rows holds a NaN)");
  }

  if (!layout.movement.empty()) {
    rec.movement = read_flags(f, movement);
    rec.movement_t_ns.resize(n);
    for (std::size_t i = 0; i < n; ++i) rec.movement_t_ns[i] = t_of(i);
  }
  return rec;
}

}  // namespace otsimu::recording
