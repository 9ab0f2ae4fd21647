#include "bench/scenario/archive.hpp"

#include <charconv>
#include <cstdio>
#include <cstdlib>

namespace otsimu {

Vec3 YamlReadArchive::broadcast_vec3(std::string_view key, const Vec3& fallback, const Range& range) const {
  const auto number = [&](const ConfigNode& n) {
    const std::string& s = n.scalar();
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (!n.is_scalar() || n.quoted() || s.empty() || end != s.c_str() + s.size() || !std::isfinite(v))
      r_.fail_at(key, "expected a number, got " + n.describe());
    if (!range.contains(v)) r_.fail_at(key, "expected numbers " + range.describe() + ", got " + s);
    return v;
  };
  Vec3 v = fallback;
  const ConfigNode* n = r_.raw(key);
  if (n && n->is_scalar()) {
    v = Vec3::Constant(number(*n));
  } else if (n && n->is_sequence() && n->items().size() == 3) {
    for (int i = 0; i < 3; ++i) v[i] = number(n->items()[static_cast<std::size_t>(i)]);
  } else if (n && !n->is_null()) {
    r_.fail_at(key, "expected a number or a sequence of 3 numbers, got " + n->describe());
  }
  return v;
}

std::optional<Quat> YamlReadArchive::quat(std::string_view key, bool required) const {
  const auto v = required ? std::optional(r_.require<std::vector<double>>(key)) : r_.maybe<std::vector<double>>(key);
  if (!v) return std::nullopt;
  if (v->size() != 4) r_.fail_at(key, "expected 4 numbers [w, x, y, z], got " + std::to_string(v->size()));
  const Quat q((*v)[0], (*v)[1], (*v)[2], (*v)[3]);
  if (!(std::abs(q.norm() - 1.0) <= 1e-3))
    r_.fail_at(key, "not a unit quaternion (norm " + std::to_string(q.norm()) + ")");
  return q.normalized();
}

void YamlWriteArchive::line(std::string_view key, const std::string& value, std::string_view note) {
  text_.append(static_cast<std::size_t>(indent_), ' ');
  text_ += key;
  text_ += ':';
  if (!value.empty()) text_ += ' ' + value;
  if (!note.empty()) text_ += "   # " + std::string(note);
  text_ += '\n';
}

// An item's lines are indented by 4 under the sequence's key: the first one gets the "- ".
void YamlWriteArchive::add_item(const std::string& item_text) {
  const std::string dash = std::string(static_cast<std::size_t>(indent_ + 2), ' ') + "- ";
  if (item_text.empty()) {
    text_ += dash + "{}\n";
    return;
  }
  text_ += dash + item_text.substr(static_cast<std::size_t>(indent_ + 4));
}

std::string YamlWriteArchive::number(double v) const {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[64];
  if (precision_ > 0) {
    std::snprintf(buf, sizeof buf, "%.*g", precision_, v);
    return buf;
  }
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

// Plain when it cannot be read as anything but this string, else double-quoted.
std::string YamlWriteArchive::text(const std::string& v) const {
  bool plain = !v.empty() && v != "true" && v != "false" && v != "null" && v != "~";
  for (const char c : v) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                    c == '/' || c == '.' || c == '-' || c == '+';
    plain = plain && ok;
  }
  if (plain) {
    char* end = nullptr;
    std::strtod(v.c_str(), &end);
    plain = end != v.c_str() + v.size() && v.front() != '-' && v.front() != '.';
  }
  if (plain) return v;
  std::string out = "\"";
  for (const char c : v) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string YamlWriteArchive::list(const std::vector<double>& v) const {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + number(v[i]);
  return out + "]";
}

}  // namespace otsimu
