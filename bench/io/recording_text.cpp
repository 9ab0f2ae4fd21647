#include "bench/io/recording_text.hpp"

#include <array>
#include <charconv>
#include <cmath>

#include <Eigen/SVD>

namespace otsimu::recording::detail {

// ---- text helpers ---------------------------------------------------------------------------

std::string_view trim(std::string_view s) {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

std::string_view unquote(std::string_view s) {
  s = trim(s);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = trim(s.substr(1, s.size() - 2));
  return s;
}

void split_fields(std::string_view line, char delim, std::vector<std::string_view>& out) {
  out.clear();
  if (delim == ' ') {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
      if (i >= line.size()) break;
      const std::size_t start = i;
      while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
      out.push_back(line.substr(start, i - start));
    }
    return;
  }
  std::size_t start = 0;
  bool quoted = false;
  for (std::size_t i = 0; i <= line.size(); ++i) {
    if (i < line.size() && line[i] == '"') quoted = !quoted;
    if (i == line.size() || (line[i] == delim && !quoted)) {
      out.push_back(unquote(line.substr(start, i - start)));
      start = i + 1;
    }
  }
}

NumberStatus parse_double(std::string_view s, double& out) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return NumberStatus::unparsable;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), out);
  if (res.ec == std::errc::result_out_of_range) return NumberStatus::non_finite;
  if (res.ec != std::errc() || res.ptr != s.data() + s.size()) return NumberStatus::unparsable;
  return std::isfinite(out) ? NumberStatus::ok : NumberStatus::non_finite;
}

int unit_exponent(TimeUnit u) {
  switch (u) {
    case TimeUnit::s: return 9;
    case TimeUnit::ms: return 6;
    case TimeUnit::us: return 3;
    case TimeUnit::ns: return 0;
  }
  return 0;
}

thread_local std::size_t g_time_overflows = 0;

NumberStatus parse_time(std::string_view s, TimeUnit unit, TimeNs& out) {
  if (parse_time_ns(s, unit, out)) return NumberStatus::ok;
  double d = 0;
  const NumberStatus st = parse_double(s, d);
  if (st == NumberStatus::ok) ++g_time_overflows;
  return st == NumberStatus::unparsable ? NumberStatus::unparsable : NumberStatus::non_finite;
}

// ---- rotation checks ------------------------------------------------------------------------

RotationCheck check_matrix(const Mat3& M, double tolerance) {
  RotationCheck c;
  c.defect = (M.transpose() * M - Mat3::Identity()).cwiseAbs().maxCoeff();
  if (!(c.defect <= tolerance) || !(M.determinant() > 0.0)) return c;
  // Nearest rotation (polar factor U V^T); det > 0 and a small defect keep it proper.
  const Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  c.q = Quat(Mat3(svd.matrixU() * svd.matrixV().transpose())).normalized();
  c.ok = true;
  return c;
}

RotationCheck check_quat(const Quat& q, double tolerance) {
  RotationCheck c;
  const double n = q.norm();
  c.defect = std::abs(n - 1.0);
  if (!(c.defect <= tolerance)) return c;
  c.q = Quat(q.w() / n, q.x() / n, q.y() / n, q.z() / n);
  c.ok = true;
  return c;
}

bool is_comment_or_blank(std::string_view line, const std::string& prefix) {
  const std::string_view t = trim(line);
  if (t.empty()) return true;
  return !prefix.empty() && t.substr(0, prefix.size()) == prefix;
}

std::ifstream open_or_throw(const std::filesystem::path& file) {
  namespace fs = std::filesystem;
  ReadReport r;
  r.source = file.string();
  const auto fail = [&](const std::string& why) {
    throw RecordingError(file.string() + ": cannot open for reading: " + why, r);
  };
  std::error_code ec;
  const fs::file_status st = fs::status(file, ec);
  if (ec) fail(ec.message());
  if (st.type() == fs::file_type::directory) fail("is a directory");
  if (st.type() != fs::file_type::regular) fail("not a regular file");
  const std::uintmax_t size = fs::file_size(file, ec);
  if (ec) fail(ec.message());
  if (size > kMaxRecordingBytes) {
    fail(std::to_string(size) + " bytes, larger than the " + std::to_string(kMaxRecordingBytes >> 20) +
         " MiB limit");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) fail("cannot open");
  return in;
}

std::string shown(std::string_view s) {
  std::string out;
  for (std::size_t i = 0; i < s.size() && i < 40; ++i) {
    const auto u = static_cast<unsigned char>(s[i]);
    if (u < 0x20 || u >= 0x7f) {
      static const char* const kHex = "0123456789ABCDEF";
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 15];
    } else {
      out += s[i];
    }
  }
  if (s.size() > 40) out += "...";
  return out;
}

std::string shortest(double v) {
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), res.ptr);
}

}  // namespace otsimu::recording::detail
