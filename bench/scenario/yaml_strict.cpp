#include "bench/scenario/yaml_strict.hpp"

// YamlReader and ConfigError; loading a ConfigNode is config_node.cpp.
#include <algorithm>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>

#include "bench/io/did_you_mean.hpp"
#include "bench/scenario/yaml_detail.hpp"

namespace otsimu {

namespace fs = std::filesystem;
using yaml_detail::item_path;
using yaml_detail::parse_double;
using yaml_detail::throw_at;
using yaml_detail::type_error;

namespace {

// Key paths in messages: non-printable bytes as \xNN, cut after 120 bytes.
std::string printable(std::string_view s) {
  std::string out;
  for (std::size_t i = 0; i < s.size() && i < 120; ++i) {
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
  if (s.size() > 120) out += "...";
  return out;
}

std::string format_what(const std::string& file, int line, int column, const std::string& key_path,
                        const std::string& message) {
  std::string out = file.empty() ? std::string("<unknown>") : file;
  if (line > 0) {
    out += ':';
    out += std::to_string(line);
    if (column > 0) {
      out += ':';
      out += std::to_string(column);
    }
  }
  out += ": ";
  if (!key_path.empty()) out += printable(key_path) + ": ";
  out += message;
  return out;
}

template <class I>
std::optional<I> parse_integer(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return std::nullopt;
  I v = 0;
  const auto res = std::from_chars(text.data(), text.data() + text.size(), v);
  if (res.ec != std::errc() || res.ptr != text.data() + text.size()) return std::nullopt;
  return v;
}

bool is_plain(const ConfigNode& n) { return n.is_scalar() && !n.quoted(); }

std::string with_range(const std::string& what, const Range& range) {
  const std::string r = range.describe();
  return r.empty() ? what : what + " " + r;
}

double to_double(const ConfigNode& n, const std::string& path, const Range& range) {
  const std::string expected = with_range("a number", range);
  const auto v = is_plain(n) ? parse_double(n.scalar()) : std::nullopt;
  if (!v || !range.contains(*v)) type_error(n, path, expected);
  return *v;
}

template <class I>
I to_integer(const ConfigNode& n, const std::string& path, const Range& range) {
  std::string expected = with_range(std::is_signed_v<I> ? "an integer" : "a non-negative integer",
                                    range);
  const auto v = is_plain(n) ? parse_integer<I>(n.scalar()) : std::nullopt;
  if (!v) {
    // Distinguish "not an integer" from "an integer too large for the field".
    if (is_plain(n) && parse_integer<long long>(n.scalar()) && sizeof(I) < sizeof(long long)) {
      expected += " that fits " + std::to_string(sizeof(I) * CHAR_BIT) + " bits";
    }
    type_error(n, path, expected);
  }
  if (!range.contains(static_cast<double>(*v))) type_error(n, path, expected);
  return *v;
}

bool to_bool(const ConfigNode& n, const std::string& path) {
  if (is_plain(n)) {
    const std::string& s = n.scalar();
    if (s == "true" || s == "True" || s == "TRUE") return true;
    if (s == "false" || s == "False" || s == "FALSE") return false;
  }
  type_error(n, path, "true or false");
}

std::string to_string(const ConfigNode& n, const std::string& path) {
  if (!n.is_scalar()) type_error(n, path, "a string");
  return n.scalar();
}

Vec3 to_vec3(const ConfigNode& n, const std::string& path, const Range& range) {
  if (!n.is_sequence() || n.items().size() != 3) {
    type_error(n, path, with_range("a sequence of 3 numbers", range));
  }
  Vec3 v;
  for (std::size_t i = 0; i < 3; ++i) {
    v[static_cast<Eigen::Index>(i)] = to_double(n.items()[i], item_path(path, i), range);
  }
  return v;
}

template <class T, class F>
std::vector<T> to_list(const ConfigNode& n, const std::string& path, const std::string& what,
                       F&& convert_item) {
  if (!n.is_sequence()) type_error(n, path, "a sequence of " + what);
  std::vector<T> out;
  out.reserve(n.items().size());
  for (std::size_t i = 0; i < n.items().size(); ++i) {
    out.push_back(convert_item(n.items()[i], item_path(path, i)));
  }
  return out;
}

template <class T>
T convert(const ConfigNode& n, const std::string& path, const Range& range) {
  if constexpr (std::is_same_v<T, double>) {
    return to_double(n, path, range);
  } else if constexpr (std::is_same_v<T, bool>) {
    return to_bool(n, path);
  } else if constexpr (std::is_integral_v<T>) {
    return to_integer<T>(n, path, range);
  } else if constexpr (std::is_same_v<T, std::string>) {
    return to_string(n, path);
  } else if constexpr (std::is_same_v<T, Vec3>) {
    return to_vec3(n, path, range);
  } else if constexpr (std::is_same_v<T, std::vector<double>>) {
    return to_list<double>(n, path, with_range("numbers", range),
                           [&](const ConfigNode& x, const std::string& p) {
                             return to_double(x, p, range);
                           });
  } else if constexpr (std::is_same_v<T, std::vector<int>>) {
    return to_list<int>(n, path, with_range("integers", range),
                        [&](const ConfigNode& x, const std::string& p) {
                          return to_integer<int>(x, p, range);
                        });
  } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
    return to_list<std::string>(n, path, "strings", [&](const ConfigNode& x, const std::string& p) {
      return to_string(x, p);
    });
  } else {
    static_assert(std::is_same_v<T, std::vector<Vec3>>);
    return to_list<Vec3>(n, path, "3-vectors", [&](const ConfigNode& x, const std::string& p) {
      return to_vec3(x, p, range);
    });
  }
}

}  // namespace

ConfigError::ConfigError(std::string file, int line, int column, std::string key_path,
                         std::string message)
    : std::runtime_error(format_what(file, line, column, key_path, message)),
      file_(std::move(file)),
      line_(line),
      column_(column),
      key_path_(std::move(key_path)),
      message_(std::move(message)) {}

// ---------------------------------------------------------------------------------------------
// YamlReader

struct YamlReader::State {
  std::shared_ptr<const ConfigNode> node;
  std::string path;
  std::vector<char> consumed;   // per member
  std::vector<std::string> known;  // keys the schema asked about, for suggestions
  std::vector<std::shared_ptr<State>> children;

  void note_known(std::string_view key) {
    if (std::find(known.begin(), known.end(), key) == known.end()) known.emplace_back(key);
  }
  std::string path_of(std::string_view key) const {
    return path.empty() ? std::string(key) : path + "." + std::string(key);
  }
};

YamlReader::YamlReader(std::shared_ptr<State> state) : state_(std::move(state)) {}

YamlReader::YamlReader(ConfigNode node, std::string key_path) {
  if (!node.is_map() && !node.is_null()) {
    type_error(node, key_path, "a mapping");
  }
  state_ = std::make_shared<State>();
  state_->node = std::make_shared<const ConfigNode>(std::move(node));
  state_->path = std::move(key_path);
  state_->consumed.assign(state_->node->members().size(), 0);
}

YamlReader YamlReader::from_file(const fs::path& path) {
  ConfigNode root = load_yaml_file(path);
  return YamlReader(std::move(root), "");
}

YamlReader YamlReader::make_child(const ConfigNode& node, std::string path) const {
  if (!node.is_map() && !node.is_null()) type_error(node, path, "a mapping");
  auto s = std::make_shared<State>();
  // Aliasing: the child keeps the whole tree alive while pointing at its own mapping.
  s->node = std::shared_ptr<const ConfigNode>(state_->node, &node);
  s->path = std::move(path);
  s->consumed.assign(node.members().size(), 0);
  state_->children.push_back(s);
  return YamlReader(std::move(s));
}

const ConfigNode* YamlReader::take(std::string_view key, bool null_is_absent) const {
  state_->note_known(key);
  const auto& members = state_->node->members();
  for (std::size_t i = 0; i < members.size(); ++i) {
    if (members[i].key == key) {
      state_->consumed[i] = 1;
      if (null_is_absent && members[i].value.is_null()) return nullptr;
      return &members[i].value;
    }
  }
  return nullptr;
}

std::string YamlReader::path_of(std::string_view key) const { return state_->path_of(key); }
const std::string& YamlReader::path() const { return state_->path; }
const SourceLocation& YamlReader::location() const { return state_->node->location(); }

SourceLocation YamlReader::location_of(std::string_view key) const {
  if (const ConfigNode::Member* m = state_->node->find(key)) return m->value.location();
  return location();
}

void YamlReader::fail_at(std::string_view key, const std::string& message) const {
  throw_at(location_of(key), path_of(key), message);
}

void YamlReader::fail(const std::string& message) const {
  throw_at(location(), path(), message);
}

template <YamlValue T>
T YamlReader::require(std::string_view key, const Range& range) const {
  const ConfigNode* n = take(key, false);
  if (n == nullptr) fail_at(key, "missing required key");
  return convert<T>(*n, path_of(key), range);
}

template <YamlValue T>
T YamlReader::get(std::string_view key, const T& fallback, const Range& range) const {
  const ConfigNode* n = take(key, true);
  return n != nullptr ? convert<T>(*n, path_of(key), range) : fallback;
}

template <YamlValue T>
std::optional<T> YamlReader::maybe(std::string_view key, const Range& range) const {
  const ConfigNode* n = take(key, true);
  if (n == nullptr) return std::nullopt;
  return convert<T>(*n, path_of(key), range);
}

#define OTSIMU_YAML_INSTANTIATE(T)                                                       \
  template T YamlReader::require<T>(std::string_view, const Range&) const;               \
  template T YamlReader::get<T>(std::string_view, const T&, const Range&) const;         \
  template std::optional<T> YamlReader::maybe<T>(std::string_view, const Range&) const;
OTSIMU_YAML_INSTANTIATE(double)
OTSIMU_YAML_INSTANTIATE(int)
OTSIMU_YAML_INSTANTIATE(std::int64_t)
OTSIMU_YAML_INSTANTIATE(std::uint64_t)
OTSIMU_YAML_INSTANTIATE(bool)
OTSIMU_YAML_INSTANTIATE(std::string)
OTSIMU_YAML_INSTANTIATE(Vec3)
OTSIMU_YAML_INSTANTIATE(std::vector<double>)
OTSIMU_YAML_INSTANTIATE(std::vector<int>)
OTSIMU_YAML_INSTANTIATE(std::vector<std::string>)
OTSIMU_YAML_INSTANTIATE(std::vector<Vec3>)
#undef OTSIMU_YAML_INSTANTIATE

std::optional<std::size_t> YamlReader::choose(std::string_view key,
                                              const std::vector<std::string_view>& names,
                                              bool optional) const {
  const ConfigNode* n = take(key, optional);
  if (n == nullptr) {
    if (optional) return std::nullopt;
    fail_at(key, "missing required key");
  }
  std::string list;
  for (std::string_view name : names) list += (list.empty() ? "" : ", ") + std::string(name);
  std::string expected = "one of {" + list + "}";
  if (n->is_scalar()) {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == n->scalar()) return i;
    }
    const std::vector<std::string> candidates(names.begin(), names.end());
    if (const auto hint = cli::closest_match(n->scalar(), candidates)) {
      throw_at(n->location(), path_of(key),
               "expected " + expected + ", got " + n->describe() + "; did you mean '" + *hint +
                   "'?");
    }
  }
  type_error(*n, path_of(key), expected);
}

YamlReader YamlReader::child(std::string_view key) const {
  const ConfigNode* n = take(key, false);
  if (n == nullptr) fail_at(key, "missing required key");
  return make_child(*n, path_of(key));
}

std::optional<YamlReader> YamlReader::maybe_child(std::string_view key) const {
  const ConfigNode* n = take(key, true);
  if (n == nullptr) return std::nullopt;
  return make_child(*n, path_of(key));
}

std::vector<YamlReader> YamlReader::require_maps(std::string_view key) const {
  const ConfigNode* n = take(key, false);
  if (n == nullptr) fail_at(key, "missing required key");
  if (!n->is_sequence()) type_error(*n, path_of(key), "a sequence of mappings");
  std::vector<YamlReader> out;
  for (std::size_t i = 0; i < n->items().size(); ++i) {
    const ConfigNode& item = n->items()[i];
    const std::string p = item_path(path_of(key), i);
    if (!item.is_map()) type_error(item, p, "a mapping");
    out.push_back(make_child(item, p));
  }
  return out;
}

std::vector<YamlReader> YamlReader::get_maps(std::string_view key) const {
  const ConfigNode::Member* m = state_->node->find(key);
  if (m == nullptr || m->value.is_null()) {
    take(key, true);
    return {};
  }
  return require_maps(key);
}

const ConfigNode* YamlReader::raw(std::string_view key) const { return take(key, false); }

bool YamlReader::has(std::string_view key) const {
  state_->note_known(key);
  return state_->node->find(key) != nullptr;
}

std::vector<std::string> YamlReader::keys() const {
  std::vector<std::string> out;
  for (const ConfigNode::Member& m : state_->node->members()) out.push_back(m.key);
  return out;
}

void YamlReader::finish() const {
  const auto& members = state_->node->members();
  for (std::size_t i = 0; i < members.size(); ++i) {
    if (state_->consumed[i]) continue;
    const ConfigNode::Member& m = members[i];
    std::string message = "unknown key";
    if (const auto hint = cli::closest_match(m.key, state_->known)) {
      message += "; did you mean '" + *hint + "'?";
    } else if (!state_->known.empty()) {
      std::string list;
      for (const std::string& k : state_->known) list += (list.empty() ? "" : ", ") + k;
      message += " (known keys: " + list + ")";
    }
    throw_at(m.key_location, path_of(m.key), message);
  }
  for (const auto& c : state_->children) YamlReader(c).finish();
}

}  // namespace otsimu
