// The CSV writers of sim/sensors/stream.hpp (imu.csv, ots.csv, truth.csv); the readers are in
// stream.cpp.
#include "sim/sensors/stream.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

namespace otsimu::sensors {

// ---- CSV writing ------------------------------------------------------------------------------
//
// Rows are formatted straight into a reused 1 MiB buffer through raw pointers, and the buffer
// goes to its sink (a std::string or a FILE) when nearly full: no per-number std::string calls
// and, for files, no transient copy of the whole text (page faults on fresh memory cost as much
// as the formatting itself).

namespace {

constexpr std::size_t kMaxRow = 2048;  // generous upper bound of one formatted row [chars]

char* put_int(char* p, std::int64_t x) { return std::to_chars(p, p + 24, x).ptr; }
char* put_shortest(char* p, double x) { return std::to_chars(p, p + 32, x).ptr; }

constexpr char kDigitPairs[] =
    "0001020304050607080910111213141516171819202122232425262728293031323334353637383940414243444546474849"
    "5051525354555657585960616263646566676869707172737475767778798081828384858687888990919293949596979899";

// x rounded to 12 decimals with trailing zeros dropped ("0.25", "-3", "1.000000000001"); about
// 2.5x faster than the shortest round-trip form, which matters for truth.csv (1.9 million numbers
// per simulated minute). |x| >= 9e6 (where x * 1e12 would overflow int64) and non-finite values
// use the shortest round-trip form.
char* put_fixed12(char* p, double x) {
  if (!(std::abs(x) < 9.0e6)) return put_shortest(p, x);
  const auto v = static_cast<std::int64_t>(std::nearbyint(x * 1e12));
  std::uint64_t u;
  if (v < 0) {
    *p++ = '-';
    u = 0 - static_cast<std::uint64_t>(v);
  } else {
    u = static_cast<std::uint64_t>(v);
  }
  p = std::to_chars(p, p + 24, u / 1'000'000'000'000ULL).ptr;
  const std::uint64_t frac = u % 1'000'000'000'000ULL;
  if (frac == 0) return p;
  *p++ = '.';
  char d[12];
  auto hi = static_cast<std::uint32_t>(frac / 1'000'000);
  auto lo = static_cast<std::uint32_t>(frac % 1'000'000);
  for (int i = 2; i >= 0; --i) {
    std::memcpy(d + 2 * i, kDigitPairs + 2 * (hi % 100), 2);
    std::memcpy(d + 6 + 2 * i, kDigitPairs + 2 * (lo % 100), 2);
    hi /= 100;
    lo /= 100;
  }
  int n = 12;
  while (d[n - 1] == '0') --n;
  std::memcpy(p, d, 12);
  return p + n;
}

char* put_text(char* p, std::string_view s) {
  std::memcpy(p, s.data(), s.size());
  return p + s.size();
}

char* put_vec_shortest(char* p, const Vec3& v) {
  p = put_shortest(p, v.x());
  *p++ = ',';
  p = put_shortest(p, v.y());
  *p++ = ',';
  return put_shortest(p, v.z());
}

char* put_quat_shortest(char* p, const Quat& q) {
  p = put_shortest(p, q.w());
  *p++ = ',';
  p = put_shortest(p, q.x());
  *p++ = ',';
  p = put_shortest(p, q.y());
  *p++ = ',';
  return put_shortest(p, q.z());
}

char* imu_row(char* p, const ImuSample& s) {
  p = put_int(p, s.t_ns);
  p = put_text(p, s.imu == ImuId::I1 ? ",I1," : ",I2,");
  p = put_vec_shortest(p, s.gyro_rad_s);
  *p++ = ',';
  p = put_vec_shortest(p, s.accel_m_s2);
  *p++ = '\n';
  return p;
}

char* ots_row(char* p, const OtsSample& s, const OtsHidden* reason) {
  p = put_int(p, s.t_ns);
  *p++ = ',';
  p = put_int(p, s.arrival_ns);
  p = put_text(p, s.visible ? ",1," : ",0,");
  p = put_int(p, s.spheres_seen);
  *p++ = ',';
  p = put_quat_shortest(p, s.q_OM);
  *p++ = ',';
  p = put_vec_shortest(p, s.p_OM_O);
  if (reason != nullptr) {
    *p++ = ',';
    p = put_text(p, to_string(*reason));
  }
  *p++ = '\n';
  return p;
}

// truth.csv columns that repeat the previous row's value (a static OTS, a fixed IMU1, ...)
// reuse its text instead of formatting it again.
class TruthRowWriter {
 public:
  char* row(char* p, const TruthSample& s) {
    col_ = 0;
    p = put_int(p, s.t_ns);
    p = quat(p, s.q_OM);
    p = vec(p, s.p_OM_O);
    p = vec(p, s.p_OT_O);
    p = num(p, s.stage_angle_rad);
    *p++ = ',';
    p = put_int(p, s.sphere_visible_mask);
    p = quat(p, s.q_OI1);
    p = quat(p, s.q_OI2);
    p = vec(p, s.omega_I1_I1);
    p = vec(p, s.omega_I2_I2);
    p = vec(p, s.f_I1_I1);
    p = vec(p, s.f_I2_I2);
    *p++ = '\n';
    return p;
  }

 private:
  char* num(char* p, double x) {
    *p++ = ',';
    Entry& e = cols_[col_++];
    std::uint64_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    if (!e.valid || e.bits != bits) {
      e.len = static_cast<std::size_t>(put_fixed12(e.text, x) - e.text);
      e.bits = bits;
      e.valid = true;
    }
    std::memcpy(p, e.text, e.len);
    return p + e.len;
  }
  char* vec(char* p, const Vec3& v) { return num(num(num(p, v.x()), v.y()), v.z()); }
  char* quat(char* p, const Quat& q) { return num(num(num(num(p, q.w()), q.x()), q.y()), q.z()); }

  struct Entry {
    std::uint64_t bits = 0;
    char text[40] = {};
    std::size_t len = 0;
    bool valid = false;
  };
  std::array<Entry, 31> cols_{};
  std::size_t col_ = 0;
};

// The header line, then rows formatted by row(char*) -> char* into a reused buffer that goes to
// sink(const char*, n) whenever the next row might not fit, and at flush().
template <class Sink>
class RowEmitter {
 public:
  RowEmitter(Sink& sink, std::string_view header) : sink_(sink), buf_(new char[kBuffer]), p_(put_text(buf_.get(), header)) {
    *p_++ = '\n';
  }
  template <class Row>
  void add(Row&& row) {
    if (static_cast<std::size_t>(buf_.get() + kBuffer - p_) < kMaxRow) flush();
    p_ = row(p_);
  }
  void flush() {
    sink_(buf_.get(), static_cast<std::size_t>(p_ - buf_.get()));
    p_ = buf_.get();
  }

 private:
  static constexpr std::size_t kBuffer = std::size_t{1} << 20;
  Sink& sink_;
  const std::unique_ptr<char[]> buf_;
  char* p_;
};

// Formats `count` rows with row(char*, i) -> char*; sink(const char*, n).
template <class Sink, class Row>
void emit(Sink&& sink, std::string_view header, std::size_t count, Row&& row) {
  RowEmitter<Sink> e(sink, header);
  for (std::size_t i = 0; i < count; ++i) e.add([&](char* p) { return row(p, i); });
  e.flush();
}

template <class Row>
std::string emit_string(std::string_view header, std::size_t count, std::size_t row_guess, Row&& row) {
  std::string out;
  out.reserve(header.size() + 1 + count * row_guess);
  emit([&](const char* d, std::size_t n) { out.append(d, n); }, header, count, row);
  return out;
}

// Runs body(sink) with a sink(const char*, n) that writes to `path`; std::runtime_error naming
// the path when that fails.
template <class Body>
void with_file_sink(const std::filesystem::path& path, Body&& body) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) throw std::runtime_error("cannot open " + path.string() + " for writing: " + std::strerror(errno));
  bool ok = true;
  int err = 0;
  auto sink = [&](const char* d, std::size_t n) {
    if (ok && std::fwrite(d, 1, n, f) != n) {
      ok = false;
      err = errno;
    }
  };
  try {
    body(sink);
  } catch (...) {
    std::fclose(f);
    throw;
  }
  if (std::fclose(f) != 0 && ok) {
    ok = false;
    err = errno;
  }
  if (!ok) throw std::runtime_error("cannot write " + path.string() + ": " + std::strerror(err));
}

// Writes the rows to `path`; std::runtime_error naming the path when that fails.
template <class Row>
void emit_file(const std::filesystem::path& path, std::string_view header, std::size_t count, Row&& row) {
  with_file_sink(path, [&](auto& sink) { emit(sink, header, count, row); });
}

std::string ots_header(bool with_reason) {
  std::string h(kOtsCsvHeader);
  if (with_reason) h += ",reason";
  return h;
}

void check_reasons(std::span<const OtsSample> samples, std::span<const OtsHidden> reasons, const char* fn) {
  if (!reasons.empty() && reasons.size() != samples.size()) {
    throw std::invalid_argument(std::string(fn) + ": " + std::to_string(reasons.size()) + " reasons for " +
                                std::to_string(samples.size()) + " samples");
  }
}


}  // namespace

std::string format_imu_csv(std::span<const ImuSample> samples) {
  return emit_string(kImuCsvHeader, samples.size(), 130, [&](char* p, std::size_t i) { return imu_row(p, samples[i]); });
}

std::string format_ots_csv(std::span<const OtsSample> samples, std::span<const OtsHidden> reasons) {
  check_reasons(samples, reasons, "format_ots_csv");
  return emit_string(ots_header(!reasons.empty()), samples.size(), 180, [&](char* p, std::size_t i) {
    return ots_row(p, samples[i], reasons.empty() ? nullptr : &reasons[i]);
  });
}

std::string format_truth_csv(std::span<const TruthSample> samples) {
  TruthRowWriter w;
  return emit_string(kTruthCsvHeader, samples.size(), 400, [&](char* p, std::size_t i) { return w.row(p, samples[i]); });
}

void write_imu_csv(const std::filesystem::path& path, std::span<const ImuSample> samples) {
  emit_file(path, kImuCsvHeader, samples.size(), [&](char* p, std::size_t i) { return imu_row(p, samples[i]); });
}

void write_ots_csv(const std::filesystem::path& path, std::span<const OtsSample> samples,
                   std::span<const OtsHidden> reasons) {
  check_reasons(samples, reasons, "write_ots_csv");
  emit_file(path, ots_header(!reasons.empty()), samples.size(), [&](char* p, std::size_t i) {
    return ots_row(p, samples[i], reasons.empty() ? nullptr : &reasons[i]);
  });
}

void write_truth_csv(const std::filesystem::path& path, std::span<const TruthSample> samples) {
  TruthRowWriter w;
  emit_file(path, kTruthCsvHeader, samples.size(), [&](char* p, std::size_t i) { return w.row(p, samples[i]); });
}

void write_truth_csv(const std::filesystem::path& path, const TruthProgress& progress) {
  TruthRowWriter w;
  with_file_sink(path, [&](auto& sink) {
    RowEmitter e(sink, kTruthCsvHeader);
    const TruthProgress::Reading reading(progress);
    std::size_t written = 0;
    for (;;) {
      const TruthProgress::Seen seen = reading.wait_beyond(written);
      const TruthSample* samples = reading.data();
      if (seen.abandoned) throw std::runtime_error("cannot write " + path.string() + ": the recording failed");
      for (; written < seen.count; ++written) e.add([&](char* p) { return w.row(p, samples[written]); });
      if (seen.finished) break;
    }
    e.flush();
  });
}

void write_stream_csv(const std::filesystem::path& dir, const SampleStream& stream) {
  write_imu_csv(dir / "imu.csv", stream.imu);
  write_ots_csv(dir / "ots.csv", stream.ots, stream.ots_reason);
}

}  // namespace otsimu::sensors
