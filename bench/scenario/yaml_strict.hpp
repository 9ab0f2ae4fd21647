#pragma once
// Strict YAML reading with precise errors (Drake style): unknown keys are errors, every error names
// file, line, column and the key's full path, e.g.
//   scenarios/x.yaml:12:5: ots.fle_rms_mm: expected a number >= 0, got "abc"
//
// Two layers:
//   - ConfigNode: a YAML document loaded into a small tree that remembers, for every node, the file
//     and 1-based line/column it came from. Loading resolves `include:` (see load_yaml_file;
//     config_node.cpp).
//   - YamlReader: a handle over one mapping that hands out typed, range-checked values, records
//     which keys were consumed, and whose finish() rejects the first unknown key with a
//     "did you mean" suggestion (yaml_strict.cpp).
// A config struct does not call these itself: it lists its fields in a Serialize and
// YamlReadArchive (archive.hpp) reads them through a YamlReader.
//
// Typical schema code (the layer below the archives):
//   YamlReader root(load_yaml_file(path));
//   YamlReader ots = root.child("ots");
//   const double fle_mm = ots.get<double>("fle_rms_mm", 0.25, Range::at_least(0));
//   const auto kind = root.require_enum<FilterKind>("filter", {{"paper", FilterKind::kPaper},
//                                                              {"eskf", FilterKind::kEskf}});
//   for (const YamlReader& w : root.get_maps("occlusions")) { ... }
//   root.finish();  // throws on the first unknown key anywhere in the mappings that were read
#include <concepts>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "fusion/name_value.hpp"
#include "fusion/types.hpp"

namespace YAML {
class Node;
}

namespace otsimu {

// A configuration error with its position. what() is "file:line:column: key.path: message";
// parts that are unknown are left out (line 0 = no position, empty key path = the file itself).
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, int line, int column, std::string key_path, std::string message);

  const std::string& file() const { return file_; }
  int line() const { return line_; }      // 1-based; 0 if unknown
  int column() const { return column_; }  // 1-based; 0 if unknown
  const std::string& key_path() const { return key_path_; }
  const std::string& message() const { return message_; }  // without the position prefix

 private:
  std::string file_;
  int line_;
  int column_;
  std::string key_path_;
  std::string message_;
};

// Limits on what a YAML input may be (README, "Limits and guarantees"): a regular file of at
// most kMaxYamlBytes, one document, mappings and sequences nested at most kMaxYamlDepth deep and
// at most kMaxYamlNodes nodes once aliases are expanded (a self-referencing alias or a "billion
// laughs" file is an error, not a stack overflow or a runaway allocation). Included files must be
// named *.yaml or *.yml.
inline constexpr std::size_t kMaxYamlBytes = 4u << 20;
inline constexpr int kMaxYamlDepth = 64;
inline constexpr std::size_t kMaxYamlNodes = 200000;

// Where a node came from. Lines and columns are 1-based (yaml-cpp's Mark is 0-based).
struct SourceLocation {
  std::string file;
  int line = 0;
  int column = 0;
};

// A loaded YAML node. Mappings keep their keys in file order; keys merged in from an `include:`
// follow the including mapping's own keys and keep the location in the included file.
class ConfigNode {
 public:
  enum class Kind { kNull, kScalar, kSequence, kMap };
  struct Member;  // {key, key_location, value}

  ConfigNode() = default;  // a null node

  Kind kind() const { return kind_; }
  bool is_null() const { return kind_ == Kind::kNull; }
  bool is_scalar() const { return kind_ == Kind::kScalar; }
  bool is_sequence() const { return kind_ == Kind::kSequence; }
  bool is_map() const { return kind_ == Kind::kMap; }

  const SourceLocation& location() const { return location_; }
  // Scalar text as written (without quotes). Empty for non-scalars.
  const std::string& scalar() const { return scalar_; }
  // True if the scalar was quoted or explicitly tagged (`"1.5"`, `!!str 12`): then it is a string,
  // never a number or a bool.
  bool quoted() const { return quoted_; }
  const std::vector<ConfigNode>& items() const { return items_; }  // sequence elements
  const std::vector<Member>& members() const { return members_; }  // mapping members
  const Member* find(std::string_view key) const;                  // nullptr if absent

  // For messages: `"abc"`, `12`, `null`, `a sequence of 2 items`, `a mapping`.
  std::string describe() const;

  // A copy of this mapping without `key` (unchanged if absent or not a mapping).
  ConfigNode without(std::string_view key) const;

  // Converts a yaml-cpp node (no include processing). `file` names the source in messages.
  // Duplicate keys in a mapping are a ConfigError.
  static ConfigNode from_yaml(const YAML::Node& node, const std::string& file);

 private:
  friend class ConfigNodeBuilder;  // yaml_strict.cpp: loading and include merging
  Kind kind_ = Kind::kNull;
  SourceLocation location_;
  std::string scalar_;
  bool quoted_ = false;
  std::vector<ConfigNode> items_;
  std::vector<Member> members_;
};

struct ConfigNode::Member {
  std::string key;
  SourceLocation key_location;
  ConfigNode value;
};

// Loads a YAML file into a ConfigNode. A missing or unreadable file is a ConfigError naming the
// file (line 0); a syntax error is a ConfigError at its line/column.
//
// `include:` in any mapping names another YAML file (a string, or a sequence of strings), relative
// to the directory of the file that contains it. Each included file's top level must be a mapping;
// it is merged underneath the including mapping: keys of the including mapping win, mappings
// present on both sides are merged recursively, and for a list of includes later ones win over
// earlier ones. Errors in an included file name that file; include cycles are errors. The
// `include` key itself is removed from the tree.
ConfigNode load_yaml_file(const std::filesystem::path& path);
// Same for text in memory; `source_name` is used in messages, relative includes are resolved
// against `include_base_dir`.
ConfigNode parse_yaml_string(std::string_view text, const std::string& source_name = "<string>",
                             const std::filesystem::path& include_base_dir = ".");

// `top` merged over `bottom` exactly as an include is merged: keys of `top` win, mappings present
// on both sides merge recursively, keys only in `bottom` follow (scenario variants use this).
ConfigNode merge_config(ConfigNode top, ConfigNode bottom);

// `leaf` under the mappings a dotted key names: nest_config("occlusion.accumulate_s", 5) is
// {occlusion: {accumulate_s: 5}}, the new keys located at `key_location` (grid sweeps use this).
// An empty component is a ConfigError there.
ConfigNode nest_config(std::string_view dotted_key, ConfigNode leaf, const SourceLocation& key_location);

// Range (the allowed interval of a number): fusion/name_value.hpp.

// The value types get/require/maybe support. Numbers must be finite plain scalars; integers must
// be written as integers (no "1e3", no "2.0"); bools are true/false (also True/TRUE, not yes/no);
// Vec3 is a sequence of exactly 3 numbers; lists are sequences (a range applies to each element).
template <class T>
concept YamlValue =
    std::same_as<T, double> || std::same_as<T, int> || std::same_as<T, std::int64_t> ||
    std::same_as<T, std::uint64_t> || std::same_as<T, bool> || std::same_as<T, std::string> ||
    std::same_as<T, Vec3> || std::same_as<T, std::vector<double>> ||
    std::same_as<T, std::vector<int>> || std::same_as<T, std::vector<std::string>> ||
    std::same_as<T, std::vector<Vec3>>;

template <class E>
using EnumNames = std::initializer_list<std::pair<std::string_view, E>>;

// A reader over one mapping. It is a cheap handle: copies share the same bookkeeping, so the
// member functions are const (and a reader is not thread-safe). An explicit null value of an
// optional key counts as absent.
class YamlReader {
 public:
  // Reads the mapping `node` (a null node reads as an empty mapping). `key_path` is the node's
  // path for messages ("" at the top level). Throws ConfigError if the node is not a mapping.
  explicit YamlReader(ConfigNode node, std::string key_path = "");
  // Convenience: load_yaml_file(path) and read its top level.
  static YamlReader from_file(const std::filesystem::path& path);

  // Required value: a missing key is an error ("missing required key").
  template <YamlValue T>
  T require(std::string_view key, const Range& range = {}) const;
  // Optional value with a documented default.
  template <YamlValue T>
  T get(std::string_view key, const T& fallback, const Range& range = {}) const;
  template <YamlValue T>
  std::optional<T> maybe(std::string_view key, const Range& range = {}) const;

  // A string that must be one of `names`; an unknown one is an error listing the choices and
  // suggesting the closest.
  template <class E>
  E require_enum(std::string_view key, EnumNames<E> names) const {
    return pick(names, choose(key, enum_names(names), false).value());
  }
  template <class E>
  E get_enum(std::string_view key, E fallback, EnumNames<E> names) const {
    const auto i = choose(key, enum_names(names), true);
    return i ? pick(names, *i) : fallback;
  }
  template <class E>
  std::optional<E> maybe_enum(std::string_view key, EnumNames<E> names) const {
    const auto i = choose(key, enum_names(names), true);
    return i ? std::optional<E>(pick(names, *i)) : std::nullopt;
  }

  // The index of the string at `key` in `names` (the enum getters above); nullopt if optional and
  // absent. An unknown string is an error listing the choices and suggesting the closest.
  std::optional<std::size_t> choose(std::string_view key, const std::vector<std::string_view>& names,
                                    bool optional) const;

  // Nested mappings. child() of a missing key is an error; maybe_child() returns nullopt. Their
  // unknown keys are checked by this reader's finish() as well.
  YamlReader child(std::string_view key) const;
  std::optional<YamlReader> maybe_child(std::string_view key) const;
  // A sequence of mappings (paths "key[i]"). require_maps: missing key is an error; get_maps:
  // missing key gives an empty list.
  std::vector<YamlReader> require_maps(std::string_view key) const;
  std::vector<YamlReader> get_maps(std::string_view key) const;
  // Escape hatch for shapes the typed getters do not cover: marks the key (and everything under
  // it) consumed and returns its node, or nullptr if absent.
  const ConfigNode* raw(std::string_view key) const;

  // Presence test; does not consume, but makes `key` a known name for suggestions.
  bool has(std::string_view key) const;
  // All keys of the mapping in file order (for mappings with user-chosen keys).
  std::vector<std::string> keys() const;

  // Full key path of `key` under this mapping ("ots.fle_rms_mm", "windows[1].start_s").
  std::string path_of(std::string_view key) const;
  const std::string& path() const;
  // Location of the key's value if present, else of this mapping.
  SourceLocation location_of(std::string_view key) const;
  const SourceLocation& location() const;

  // Throws a ConfigError at `key` (its value if present, else this mapping), for checks that
  // span fields, e.g. fail_at("end_s", "must be greater than start_s = 5").
  [[noreturn]] void fail_at(std::string_view key, const std::string& message) const;
  // Throws a ConfigError about this mapping as a whole.
  [[noreturn]] void fail(const std::string& message) const;

  // Throws on the first key that was never consumed, in this mapping and then in every child
  // reader handed out, in order: "unknown key; did you mean 'fle_rms_mm'?" (or the known keys).
  void finish() const;

 private:
  struct State;
  explicit YamlReader(std::shared_ptr<State> state);

  template <class E>
  static std::vector<std::string_view> enum_names(EnumNames<E> names) {
    std::vector<std::string_view> out;
    for (const auto& [name, value] : names) out.push_back(name);
    return out;
  }
  template <class E>
  static E pick(EnumNames<E> names, std::size_t i) {
    return std::data(names)[i].second;
  }
  // Looks up and consumes `key`; nullptr if absent or (when null_is_absent) explicitly null.
  const ConfigNode* take(std::string_view key, bool null_is_absent) const;
  YamlReader make_child(const ConfigNode& node, std::string path) const;

  std::shared_ptr<State> state_;
};

}  // namespace otsimu
