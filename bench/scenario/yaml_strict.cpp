#include "bench/scenario/yaml_strict.hpp"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include "bench/io/did_you_mean.hpp"

namespace otsimu {

namespace fs = std::filesystem;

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

[[noreturn]] void throw_at(const SourceLocation& where, const std::string& key_path,
                           const std::string& message) {
  throw ConfigError(where.file, where.line, where.column, key_path, message);
}

// Shortest text that reads back as the same double (for bounds in messages).
std::string short_number(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

// Quoted for a message: at most 80 bytes of the text (a long value is cut with "..."), bytes that
// are not printable ASCII as \xNN, so a message is valid UTF-8 and stays one short line.
std::string quote(std::string_view s) {
  constexpr std::size_t kShown = 80;
  const bool cut = s.size() > kShown;
  if (cut) s = s.substr(0, kShown);
  std::string out = "\"";
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (u < 0x20 || u >= 0x7f) {
      static const char* const kHex = "0123456789ABCDEF";
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 15];
    } else {
      out += c;
    }
  }
  return out + (cut ? "\"..." : "\"");
}

// YAML plain scalars that are numbers: decimal integers and floats, optional sign. No YAML 1.1
// oddities (hex, octal, sexagesimal, ".inf") and no non-finite values.
std::optional<double> parse_double(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return std::nullopt;
  double v = 0;
  const auto res = std::from_chars(text.data(), text.data() + text.size(), v);
  if (res.ec != std::errc() || res.ptr != text.data() + text.size() || !std::isfinite(v)) {
    return std::nullopt;
  }
  return v;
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

[[noreturn]] void type_error(const ConfigNode& n, const std::string& path,
                             const std::string& expected) {
  throw_at(n.location(), path, "expected " + expected + ", got " + n.describe());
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

std::string item_path(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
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

std::string read_file_or_throw(const fs::path& path, const SourceLocation* included_from,
                               const std::string& include_key_path) {
  auto fail = [&](const std::string& reason) {
    if (included_from != nullptr) {
      throw_at(*included_from, include_key_path,
               "cannot read included file '" + path.string() + "': " + reason);
    }
    throw ConfigError(path.string(), 0, 0, "", "cannot read file: " + reason);
  };
  if (included_from != nullptr) {
    // Only YAML files: `include: /etc/passwd` must not echo another file's lines in messages.
    const std::string ext = path.extension().string();
    if (ext != ".yaml" && ext != ".yml") fail("an included file must be named *.yaml or *.yml");
  }
  // A regular file (after symlinks) of bounded size: not /dev/zero, a FIFO, a directory or a
  // symlink loop, and never more than kMaxYamlBytes read.
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec) fail(ec.message());
  if (st.type() == fs::file_type::not_found) fail("No such file or directory");
  if (st.type() == fs::file_type::directory) fail("is a directory");
  if (st.type() != fs::file_type::regular) fail("not a regular file");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) fail(ec.message());
  const std::string cap = "larger than the " + std::to_string(kMaxYamlBytes >> 20) + " MiB limit";
  if (size > kMaxYamlBytes) fail(cap);
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(errno != 0 ? std::strerror(errno) : "cannot open");
  // In chunks, so that the memory follows the file (a buffer of the limit per file cost 4 MiB
  // zeroed per load, include and grid value; found by fuzz/fuzz_kalibr_imu running at 40 inputs/s).
  std::string text;
  text.reserve(static_cast<std::size_t>(size) + 1);
  char chunk[1 << 16];
  while (in && text.size() <= kMaxYamlBytes) {
    in.read(chunk, sizeof chunk);
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) fail("read error");
  if (text.size() > kMaxYamlBytes) fail(cap);  // grew since the size was taken
  return text;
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
// Range

bool Range::contains(double v) const {
  if (std::isnan(v)) return false;
  if (min_exclusive ? !(v > min) : !(v >= min)) return false;
  if (max_exclusive ? !(v < max) : !(v <= max)) return false;
  return true;
}

std::string Range::describe() const {
  const bool has_min = std::isfinite(min);
  const bool has_max = std::isfinite(max);
  if (has_min && has_max) {
    return std::string("in ") + (min_exclusive ? "(" : "[") + short_number(min) + ", " +
           short_number(max) + (max_exclusive ? ")" : "]");
  }
  if (has_min) return std::string(min_exclusive ? "> " : ">= ") + short_number(min);
  if (has_max) return std::string(max_exclusive ? "< " : "<= ") + short_number(max);
  return "";
}

// ---------------------------------------------------------------------------------------------
// ConfigNode: conversion from yaml-cpp and include resolution

class ConfigNodeBuilder {
 public:
  // Aliases share yaml-cpp nodes: a self-referencing alias is a cycle and nested aliases expand
  // exponentially. The depth and the node budget bound both (kMaxYamlDepth, kMaxYamlNodes).
  struct Budget {
    std::size_t nodes = 0;
  };

  static ConfigNode convert(const YAML::Node& y, const std::string& file) {
    Budget budget;
    return convert(y, file, 0, budget);
  }

  static ConfigNode convert(const YAML::Node& y, const std::string& file, int depth,
                            Budget& budget) {
    ConfigNode n;
    const YAML::Mark m = y.Mark();
    n.location_ = {file, m.line >= 0 ? m.line + 1 : 0, m.column >= 0 ? m.column + 1 : 0};
    if (depth > kMaxYamlDepth) {
      throw_at(n.location_, "",
               "nested deeper than " + std::to_string(kMaxYamlDepth) +
                   " levels (a self-referencing alias?)");
    }
    if (++budget.nodes > kMaxYamlNodes) {
      throw_at(n.location_, "",
               "more than " + std::to_string(kMaxYamlNodes) +
                   " nodes once aliases are expanded (nested aliases?)");
    }
    switch (y.Type()) {
      case YAML::NodeType::Undefined:
      case YAML::NodeType::Null:
        n.kind_ = ConfigNode::Kind::kNull;
        break;
      case YAML::NodeType::Scalar:
        n.kind_ = ConfigNode::Kind::kScalar;
        n.scalar_ = y.Scalar();
        // yaml-cpp tags plain scalars "?" and quoted ones "!"; anything else is an explicit tag.
        n.quoted_ = y.Tag() != "?";
        break;
      case YAML::NodeType::Sequence:
        n.kind_ = ConfigNode::Kind::kSequence;
        for (const YAML::Node& item : y) {
          n.items_.push_back(convert(item, file, depth + 1, budget));
        }
        break;
      case YAML::NodeType::Map:
        n.kind_ = ConfigNode::Kind::kMap;
        for (auto it = y.begin(); it != y.end(); ++it) {
          // Copies: the iterator's operator-> returns a temporary proxy.
          const YAML::Node k = it->first;
          const YAML::Node v = it->second;
          const YAML::Mark km = k.Mark();
          const SourceLocation key_loc{file, km.line >= 0 ? km.line + 1 : 0,
                                       km.column >= 0 ? km.column + 1 : 0};
          if (!k.IsScalar()) {
            throw_at(key_loc, "", "mapping keys must be plain strings");
          }
          const std::string key = k.Scalar();
          if (const ConfigNode::Member* prev = n.find(key)) {
            throw_at(key_loc, key,
                     "duplicate key (first given at line " +
                         std::to_string(prev->key_location.line) + ")");
          }
          ConfigNode value = convert(v, file, depth + 1, budget);
          // An empty value (`ots:`) has no mark of its own: point at its key.
          if (value.is_null()) value.location_ = key_loc;
          n.members_.push_back({key, key_loc, std::move(value)});
        }
        break;
    }
    return n;
  }

  // yaml-cpp 0.7 never returns from some inputs: a ',' where a block node starts (",a",
  // "\"x\",a", found by fuzz/fuzz_kalibr_imu) makes it emit nodes, and allocate, without end. A
  // first pass counts the parser's events and stops at a bound no accepted file reaches (a node
  // is at most two events, aliases unexpanded, and kMaxYamlNodes holds after expansion); it also
  // stops at the root of a second document, which is refused anyway.
  struct EventBudget final : YAML::EventHandler {
    struct Stop {
      YAML::Mark mark;
      bool second_document;
    };
    std::size_t events = 0;
    int documents = 0;
    void node(const YAML::Mark& m) {
      if (documents > 1) throw Stop{m, true};
      tick(m);
    }
    void tick(const YAML::Mark& m) {
      if (++events > 2 * kMaxYamlNodes + 16) throw Stop{m, false};
    }
    void OnDocumentStart(const YAML::Mark& m) override {
      ++documents;
      tick(m);
    }
    void OnDocumentEnd() override {}
    void OnNull(const YAML::Mark& m, YAML::anchor_t) override { node(m); }
    void OnAlias(const YAML::Mark& m, YAML::anchor_t) override { node(m); }
    void OnScalar(const YAML::Mark& m, const std::string&, YAML::anchor_t, const std::string&) override { node(m); }
    void OnSequenceStart(const YAML::Mark& m, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
      node(m);
    }
    void OnSequenceEnd() override { ++events; }
    void OnMapStart(const YAML::Mark& m, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
      node(m);
    }
    void OnMapEnd() override { ++events; }
  };

  static ConfigNode parse(const std::string& text, const std::string& file) {
    YAML::Node root;
    const auto at = [&](const YAML::Mark& m, const std::string& message) {
      return ConfigError(file, m.line >= 0 ? m.line + 1 : 0, m.column >= 0 ? m.column + 1 : 0, "", message);
    };
    try {
      std::istringstream in(text);
      YAML::Parser parser(in);
      EventBudget budget;
      try {
        while (parser.HandleNextDocument(budget)) {
        }
      } catch (const EventBudget::Stop& stop) {
        if (stop.second_document) throw at(stop.mark, "a second YAML document (after '---'): a scenario is one document");
        throw at(stop.mark, "YAML the parser cannot finish (more than " + std::to_string(2 * kMaxYamlNodes) +
                                " events; a ',' outside [] or {}?)");
      }
      std::vector<YAML::Node> docs = YAML::LoadAll(text);
      if (docs.size() > 1) {
        const YAML::Mark m = docs[1].Mark();
        throw ConfigError(file, m.line >= 0 ? m.line + 1 : 0, m.column >= 0 ? m.column + 1 : 0,
                          "", "a second YAML document (after '---'): a scenario is one document");
      }
      if (!docs.empty()) root = docs.front();
    } catch (const YAML::DeepRecursion& e) {
      // yaml-cpp's own guard says only "bad file".
      throw ConfigError(file, e.mark.line >= 0 ? e.mark.line + 1 : 0,
                        e.mark.column >= 0 ? e.mark.column + 1 : 0, "",
                        "YAML nested too deeply (limit " + std::to_string(kMaxYamlDepth) +
                            " levels)");
    } catch (const YAML::Exception& e) {
      throw ConfigError(file, e.mark.line >= 0 ? e.mark.line + 1 : 0,
                        e.mark.column >= 0 ? e.mark.column + 1 : 0, "",
                        "YAML syntax error: " + e.msg);
    }
    ConfigNode n = convert(root, file);
    if (n.is_null() && n.location_.line == 0) n.location_ = {file, 0, 0};
    return n;
  }

  static ConfigNode load(const fs::path& path, std::vector<fs::path>& stack,
                         const SourceLocation* included_from, const std::string& include_path) {
    const std::string text = read_file_or_throw(path, included_from, include_path);
    std::error_code ec;
    fs::path canonical = fs::weakly_canonical(path, ec);
    if (ec) canonical = fs::absolute(path);
    if (std::find(stack.begin(), stack.end(), canonical) != stack.end()) {
      std::string chain;
      for (const fs::path& p : stack) chain += p.filename().string() + " -> ";
      throw_at(*included_from, include_path,
               "include cycle: " + chain + canonical.filename().string());
    }
    ConfigNode n = parse(text, path.string());
    stack.push_back(canonical);
    resolve(n, path.parent_path(), stack, "");
    stack.pop_back();
    return n;
  }

  static void resolve(ConfigNode& n, const fs::path& base, std::vector<fs::path>& stack,
                      const std::string& path) {
    if (n.is_sequence()) {
      for (std::size_t i = 0; i < n.items_.size(); ++i) {
        resolve(n.items_[i], base, stack, item_path(path, i));
      }
      return;
    }
    if (!n.is_map()) return;
    for (ConfigNode::Member& m : n.members_) {
      resolve(m.value, base, stack, path.empty() ? m.key : path + "." + m.key);
    }
    auto inc = std::find_if(n.members_.begin(), n.members_.end(),
                            [](const ConfigNode::Member& m) { return m.key == "include"; });
    if (inc == n.members_.end()) return;
    const ConfigNode spec = std::move(inc->value);
    n.members_.erase(inc);
    const std::string inc_path = path.empty() ? "include" : path + ".include";

    std::vector<const ConfigNode*> names;
    if (spec.is_scalar()) {
      names.push_back(&spec);
    } else if (spec.is_sequence()) {
      for (const ConfigNode& item : spec.items_) names.push_back(&item);
    }
    if (names.empty() || std::any_of(names.begin(), names.end(), [](const ConfigNode* x) {
          return !x->is_scalar() || x->scalar().empty();
        })) {
      type_error(spec, inc_path, "a file name or a sequence of file names");
    }

    // Later includes win over earlier ones; the including mapping wins over all of them.
    ConfigNode merged;
    merged.kind_ = ConfigNode::Kind::kMap;
    for (const ConfigNode* name : names) {
      const fs::path file = base / name->scalar();
      ConfigNode fragment = load(file, stack, &name->location(), inc_path);
      if (!fragment.is_map()) {
        throw_at(fragment.location(), "",
                 "an included file must hold a mapping at the top level, got " +
                     fragment.describe());
      }
      merged = merge(std::move(fragment), std::move(merged));
    }
    n = merge(std::move(n), std::move(merged));
  }

  // Keys of `top` win; mappings present on both sides merge recursively; keys only in `bottom`
  // are appended in their order.
  static ConfigNode merge(ConfigNode top, ConfigNode bottom) {
    for (ConfigNode::Member& b : bottom.members_) {
      auto it = std::find_if(top.members_.begin(), top.members_.end(),
                             [&](const ConfigNode::Member& t) { return t.key == b.key; });
      if (it == top.members_.end()) {
        top.members_.push_back(std::move(b));
      } else if (it->value.is_map() && b.value.is_map()) {
        it->value = merge(std::move(it->value), std::move(b.value));
      }
    }
    return top;
  }

  static ConfigNode wrap(const std::string& key, ConfigNode value, const SourceLocation& key_location) {
    ConfigNode m;
    m.kind_ = ConfigNode::Kind::kMap;
    m.location_ = key_location;
    m.members_.push_back(ConfigNode::Member{key, key_location, std::move(value)});
    return m;
  }
};

ConfigNode merge_config(ConfigNode top, ConfigNode bottom) {
  return ConfigNodeBuilder::merge(std::move(top), std::move(bottom));
}

ConfigNode nest_config(std::string_view dotted_key, ConfigNode leaf, const SourceLocation& key_location) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = dotted_key.find('.', start);
    parts.emplace_back(dotted_key.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start));
    if (dot == std::string_view::npos) break;
    start = dot + 1;
  }
  ConfigNode n = std::move(leaf);
  for (auto it = parts.rbegin(); it != parts.rend(); ++it) {
    if (it->empty())
      throw ConfigError(key_location.file, key_location.line, key_location.column, std::string(dotted_key),
                        "expected a dotted key such as occlusion.accumulate_s");
    n = ConfigNodeBuilder::wrap(*it, std::move(n), key_location);
  }
  return n;
}

ConfigNode ConfigNode::without(std::string_view key) const {
  ConfigNode copy = *this;
  std::erase_if(copy.members_, [&](const Member& m) { return m.key == key; });
  return copy;
}

const ConfigNode::Member* ConfigNode::find(std::string_view key) const {
  for (const Member& m : members_) {
    if (m.key == key) return &m;
  }
  return nullptr;
}

std::string ConfigNode::describe() const {
  switch (kind_) {
    case Kind::kNull:
      return "null";
    case Kind::kScalar:
      // Plain numbers as written; everything else as a quoted string.
      if (!quoted_ && parse_double(scalar_)) return scalar_;
      return quote(scalar_);
    case Kind::kSequence:
      return "a sequence of " + std::to_string(items_.size()) +
             (items_.size() == 1 ? " item" : " items");
    case Kind::kMap:
      return "a mapping";
  }
  return "?";
}

ConfigNode ConfigNode::from_yaml(const YAML::Node& node, const std::string& file) {
  return ConfigNodeBuilder::convert(node, file);
}

ConfigNode load_yaml_file(const fs::path& path) {
  std::vector<fs::path> stack;
  return ConfigNodeBuilder::load(path, stack, nullptr, "");
}

ConfigNode parse_yaml_string(std::string_view text, const std::string& source_name,
                             const fs::path& include_base_dir) {
  ConfigNode n = ConfigNodeBuilder::parse(std::string(text), source_name);
  std::vector<fs::path> stack;
  ConfigNodeBuilder::resolve(n, include_base_dir, stack, "");
  return n;
}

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
