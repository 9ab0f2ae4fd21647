#pragma once
// The archives that walk a config struct's field list (fusion/name_value.hpp, Drake's
// yaml_read_archive.h / yaml_write_archive.h):
//   YamlReadArchive   the strict reader (yaml_strict.hpp): every error names file:line:column and
//                     the key, unknown keys get a "did you mean"; it also echoes every value it
//                     hands out (given or default) as JSON, the effective scenario of summary.json;
//   JsonWriteArchive  a struct as JSON (the same keys, order and units);
//   YamlWriteArchive  a struct as YAML text (tuned.yaml, calibration.yaml, Kalibr's imu.yaml).
// All three offer the same calls to a Serialize:
//   Visit(NameValue)                 one field (numbers, bool, string, Vec3, Quat, number lists,
//                                    enums with names, std::optional, structs with a Serialize);
//   VisitMap(key, fn)                a nested mapping whose fields fn(archive*) visits;
//   VisitMaps(key, &vector, required, fn)  a sequence of mappings, fn(archive*, item&, index);
//   Fail(key, message)               a check that spans fields (readers throw, writers ignore).
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "bench/io/json.hpp"
#include "bench/scenario/yaml_strict.hpp"
#include "fusion/name_value.hpp"
#include "fusion/types.hpp"

namespace otsimu {
namespace archive_detail {

template <class T>
inline constexpr bool kIsOptional = false;
template <class U>
inline constexpr bool kIsOptional<std::optional<U>> = true;

template <class T, class A>
concept Serializable = requires(T& t, A* a) { t.Serialize(a); };

// The value as written from the value as stored (the field's unit, "none" for infinity).
template <class T, class V>
V written(const NameValue<T>& nv, const V& stored) {
  if constexpr (std::is_same_v<V, double>) {
    if (nv.none && !std::isfinite(stored)) return *nv.none;
    return nv.written_per_stored != 0.0 ? stored * nv.written_per_stored : stored / nv.stored_per_written;
  } else if constexpr (std::is_same_v<V, Vec3>) {
    return nv.written_per_stored != 0.0 ? Vec3(stored * nv.written_per_stored)
                                        : Vec3(stored / nv.stored_per_written);
  } else {
    return stored;
  }
}

// The value as stored from the value as written.
template <class T, class V>
V stored(const NameValue<T>& nv, const V& w) {
  if constexpr (std::is_same_v<V, double>) {
    if (nv.none && (w <= *nv.none || w < 0)) return std::numeric_limits<double>::infinity();
    return w * nv.stored_per_written;
  } else if constexpr (std::is_same_v<V, Vec3>) {
    return Vec3(w * nv.stored_per_written);
  } else {
    return w;
  }
}

template <class E>
std::string_view enum_name(std::span<const std::pair<std::string_view, E>> choices, E v) {
  for (const auto& [name, value] : choices)
    if (value == v) return name;
  return "?";
}

// What a given std::optional starts from (Eigen leaves its types uninitialised).
template <class U>
U initial() {
  if constexpr (std::is_same_v<U, Quat>) {
    return Quat::Identity();
  } else if constexpr (std::is_same_v<U, Vec3>) {
    return Vec3::Zero();
  } else {
    return U{};
  }
}

// A value as JSON, with only what every Json offers (operator=, push_back).
template <class V>
Json json_value(const V& v) {
  if constexpr (std::is_same_v<V, Vec3>) {
    Json a = Json::array();
    for (int i = 0; i < 3; ++i) a.push_back(v[i]);
    return a;
  } else if constexpr (std::is_same_v<V, Quat>) {
    Json a = Json::array();
    for (const double x : {v.w(), v.x(), v.y(), v.z()}) a.push_back(x);
    return a;
  } else if constexpr (std::is_same_v<V, std::vector<Vec3>>) {
    Json a = Json::array();
    for (const Vec3& x : v) a.push_back(json_value(x));
    return a;
  } else if constexpr (std::is_same_v<V, std::vector<double>> || std::is_same_v<V, std::vector<int>> ||
                       std::is_same_v<V, std::vector<std::string>>) {
    Json a = Json::array();
    for (const auto& x : v) a.push_back(x);
    return a;
  } else {
    Json j = v;
    return j;
  }
}

}  // namespace archive_detail

class YamlReadArchive {
 public:
  static constexpr bool kReading = true;

  // Reads the mapping of `reader`. Every value handed out is also written to `echo` (unless
  // null): given or default, in visiting order; with echo_defaults false only the given ones.
  YamlReadArchive(YamlReader reader, Json* echo, bool echo_defaults = true)
      : r_(std::move(reader)), echo_(echo), echo_defaults_(echo_defaults) {}

  template <class T>
  void Visit(const NameValue<T>& nv) {
    using namespace archive_detail;
    if constexpr (kIsOptional<T>) {
      if (!r_.has(nv.name) || r_.raw(nv.name)->is_null()) return;  // an explicit null is absent too
      if (!*nv.value) nv.value->emplace(nv.seed ? *nv.seed : initial<typename NameValue<T>::Inner>());
      Visit(nv.rebind(&**nv.value));
    } else if constexpr (Serializable<T, YamlReadArchive>) {
      VisitMap(nv.name, [&](YamlReadArchive* c) { nv.value->Serialize(c); });
    } else if constexpr (std::is_enum_v<T>) {
      std::vector<std::string_view> names;
      for (const auto& [name, value] : nv.choices) names.push_back(name);
      if (const auto i = r_.choose(nv.name, names, !nv.is_required)) *nv.value = nv.choices[*i].second;
      echo(nv.name, std::string(enum_name(nv.choices, *nv.value)));
    } else if constexpr (std::is_same_v<T, Vec3>) {
      const Vec3 w = nv.is_broadcast ? broadcast_vec3(nv.name, written(nv, *nv.value), nv.range)
                                     : read<Vec3>(nv, written(nv, *nv.value));
      *nv.value = stored(nv, w);
      echo(nv.name, json_value(w));
    } else if constexpr (std::is_same_v<T, Quat>) {
      if (const auto q = quat(nv.name, nv.is_required)) *nv.value = *q;
      echo(nv.name, json_value(*nv.value));
    } else {
      const T w = read<T>(nv, written(nv, *nv.value));
      *nv.value = stored(nv, w);
      echo(nv.name, json_value(w));
    }
  }

  template <class F>
  void VisitMap(std::string_view key, F&& fn) {
    const auto c = r_.maybe_child(key);
    Json sub = Json::object();
    YamlReadArchive child(c ? *c : YamlReader(ConfigNode(), r_.path_of(key)), echo_ ? &sub : nullptr, echo_defaults_);
    fn(&child);
    if (echo_) (*echo_)[std::string(key)] = sub;
  }

  template <class T, class F>
  void VisitMaps(std::string_view key, std::vector<T>* items, bool required, F&& fn) {
    const std::vector<YamlReader> maps = required ? r_.require_maps(key) : r_.get_maps(key);
    items->clear();
    Json arr = Json::array();
    for (std::size_t k = 0; k < maps.size(); ++k) {
      Json sub = Json::object();
      YamlReadArchive child(maps[k], echo_ ? &sub : nullptr, echo_defaults_);
      T item{};
      fn(&child, item, k);
      items->push_back(std::move(item));
      arr.push_back(sub);
    }
    if (echo_) (*echo_)[std::string(key)] = arr;
  }

  bool Has(std::string_view key) const { return r_.has(key); }
  [[noreturn]] void Fail(std::string_view key, const std::string& message) const { r_.fail_at(key, message); }
  const YamlReader& reader() const { return r_; }
  Json* echo() const { return echo_; }

 private:
  template <class T, class F>
  T read(const NameValue<F>& nv, const T& fallback) const {
    return nv.is_required ? r_.require<T>(nv.name, nv.range) : r_.get<T>(nv.name, fallback, nv.range);
  }
  void echo(std::string_view key, Json value) {
    if (echo_ && (echo_defaults_ || r_.has(key))) (*echo_)[std::string(key)] = value;
  }
  // A Vec3 that may also be written as one number meaning all three axes.
  Vec3 broadcast_vec3(std::string_view key, const Vec3& fallback, const Range& range) const;
  std::optional<Quat> quat(std::string_view key, bool required) const;

  YamlReader r_;
  Json* echo_;
  bool echo_defaults_;
};

class JsonWriteArchive {
 public:
  static constexpr bool kReading = false;
  explicit JsonWriteArchive(Json* out) : out_(out) {}

  template <class T>
  void Visit(const NameValue<T>& nv) {
    using namespace archive_detail;
    if constexpr (kIsOptional<T>) {
      if (*nv.value) Visit(nv.rebind(&**nv.value));
    } else if constexpr (Serializable<T, JsonWriteArchive>) {
      VisitMap(nv.name, [&](JsonWriteArchive* c) { nv.value->Serialize(c); });
    } else if constexpr (std::is_enum_v<T>) {
      (*out_)[std::string(nv.name)] = std::string(enum_name(nv.choices, *nv.value));
    } else {
      (*out_)[std::string(nv.name)] = json_value(written(nv, *nv.value));
    }
  }
  template <class F>
  void VisitMap(std::string_view key, F&& fn) {
    Json sub = Json::object();
    JsonWriteArchive child(&sub);
    fn(&child);
    (*out_)[std::string(key)] = sub;
  }
  template <class T, class F>
  void VisitMaps(std::string_view key, std::vector<T>* items, bool /*required*/, F&& fn) {
    Json arr = Json::array();
    for (std::size_t k = 0; k < items->size(); ++k) {
      Json sub = Json::object();
      JsonWriteArchive child(&sub);
      fn(&child, (*items)[k], k);
      arr.push_back(sub);
    }
    (*out_)[std::string(key)] = arr;
  }
  bool Has(std::string_view) const { return true; }
  void Fail(std::string_view, const std::string&) const {}

 private:
  Json* out_;
};

// YAML text in block style, numbers as the shortest text that reads back (or with `precision`
// significant digits), a field's note as a comment after its value. `keep` (if set) selects the
// fields written by name.
class YamlWriteArchive {
 public:
  static constexpr bool kReading = false;
  using Keep = bool (*)(std::string_view name, const void* context);

  explicit YamlWriteArchive(int precision = 0) : precision_(precision) {}
  // Only the fields for which keep(name, context) is true.
  YamlWriteArchive(int precision, Keep keep, const void* context)
      : precision_(precision), keep_(keep), context_(context) {}

  const std::string& str() const { return text_; }

  template <class T>
  void Visit(const NameValue<T>& nv) {
    using namespace archive_detail;
    if constexpr (kIsOptional<T>) {
      if (*nv.value) Visit(nv.rebind(&**nv.value));
    } else if constexpr (Serializable<T, YamlWriteArchive>) {
      VisitMap(nv.name, [&](YamlWriteArchive* c) { nv.value->Serialize(c); });
    } else if constexpr (std::is_enum_v<T>) {
      leaf(nv.name, std::string(enum_name(nv.choices, *nv.value)), nv.note);
    } else {
      leaf(nv.name, text(written(nv, *nv.value)), nv.note);
    }
  }
  template <class F>
  void VisitMap(std::string_view key, F&& fn) {
    YamlWriteArchive child = nested(2);
    fn(&child);
    line(key, child.text_.empty() ? "{}" : "");
    text_ += child.text_;
  }
  template <class T, class F>
  void VisitMaps(std::string_view key, std::vector<T>* items, bool /*required*/, F&& fn) {
    if (items->empty()) return line(key, "[]");
    line(key, "");
    for (std::size_t k = 0; k < items->size(); ++k) {
      YamlWriteArchive child = nested(4);
      fn(&child, (*items)[k], k);
      add_item(child.text_);
    }
  }
  bool Has(std::string_view) const { return true; }
  void Fail(std::string_view, const std::string&) const {}

 private:
  YamlWriteArchive nested(int more) const {
    YamlWriteArchive c(precision_, keep_, context_);
    c.indent_ = indent_ + more;
    return c;
  }
  void leaf(std::string_view key, const std::string& value, std::string_view note) {
    if (keep_ && !keep_(key, context_)) return;
    line(key, value, note);
  }
  void line(std::string_view key, const std::string& value, std::string_view note = {});
  void add_item(const std::string& item_text);
  std::string number(double v) const;
  std::string text(double v) const { return number(v); }
  std::string text(bool v) const { return v ? "true" : "false"; }
  std::string text(int v) const { return std::to_string(v); }
  std::string text(std::int64_t v) const { return std::to_string(v); }
  std::string text(std::uint64_t v) const { return std::to_string(v); }
  std::string text(const std::string& v) const;
  std::string text(const Vec3& v) const { return list({v[0], v[1], v[2]}); }
  std::string text(const Quat& q) const { return list({q.w(), q.x(), q.y(), q.z()}); }
  std::string text(const std::vector<double>& v) const { return list(v); }
  std::string list(const std::vector<double>& v) const;

  int precision_ = 0;
  Keep keep_ = nullptr;
  const void* context_ = nullptr;
  int indent_ = 0;
  std::string text_;
};

}  // namespace otsimu
