// ConfigNode: a YAML file loaded into a tree that remembers where each node came from, with
// includes resolved and the limits on hostile input (yaml_strict.hpp, kMaxYaml*).
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "bench/scenario/yaml_detail.hpp"
#include "bench/scenario/yaml_strict.hpp"

namespace otsimu {

namespace fs = std::filesystem;

namespace yaml_detail {

[[noreturn]] void throw_at(const SourceLocation& where, const std::string& key_path,
                           const std::string& message) {
  throw ConfigError(where.file, where.line, where.column, key_path, message);
}

[[noreturn]] void type_error(const ConfigNode& n, const std::string& path,
                             const std::string& expected) {
  throw_at(n.location(), path, "expected " + expected + ", got " + n.describe());
}

std::string item_path(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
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

}  // namespace yaml_detail

namespace {

using yaml_detail::item_path;
using yaml_detail::parse_double;
using yaml_detail::throw_at;
using yaml_detail::type_error;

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

// Where a key sits among a mapping's members while the mapping is built or merged into: a linear
// search while it is small (every real scenario's mappings are), a hash index past kLinearKeys
// members, so a hostile mapping of 150 000 keys costs its size and not its size squared (86 s
// before). Members appended since the last lookup are indexed on the next one.
class KeyIndex {
 public:
  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  explicit KeyIndex(const std::vector<ConfigNode::Member>& members) : members_(members) {}
  std::size_t find(std::string_view key) {
    if (members_.size() <= kLinearKeys) {
      for (std::size_t i = 0; i < members_.size(); ++i)
        if (members_[i].key == key) return i;
      return kNone;
    }
    for (; indexed_ < members_.size(); ++indexed_) index_.emplace(members_[indexed_].key, indexed_);
    const auto it = index_.find(std::string(key));
    return it == index_.end() ? kNone : it->second;
  }

 private:
  static constexpr std::size_t kLinearKeys = 32;
  const std::vector<ConfigNode::Member>& members_;
  std::unordered_map<std::string, std::size_t> index_;
  std::size_t indexed_ = 0;
};
}  // namespace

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
        KeyIndex keys(n.members_);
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
          if (const std::size_t prev = keys.find(key); prev != KeyIndex::kNone) {
            throw_at(key_loc, key,
                     "duplicate key (first given at line " + std::to_string(n.members_[prev].key_location.line) + ")");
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
    KeyIndex keys(top.members_);
    for (ConfigNode::Member& b : bottom.members_) {
      const std::size_t at = keys.find(b.key);
      if (at == KeyIndex::kNone) {
        top.members_.push_back(std::move(b));
      } else if (ConfigNode& t = top.members_[at].value; t.is_map() && b.value.is_map()) {
        t = merge(std::move(t), std::move(b.value));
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

}  // namespace otsimu
