#pragma once
// One list of a config struct's fields (Drake's idiom: common/name_value.h and the Serialize of
// multibody/plant/multibody_plant_config.h). A struct lists its fields once,
//   template <typename Archive>
//   void Serialize(Archive* a) {
//     a->Visit(OTSIMU_NVP(rate_hz).in(Range::between(1, 1000)));
//     a->Visit(OTSIMU_NVP(latency_ms));
//   }
// and archives walk that list: the strict YAML reader, the effective-scenario echo, the YAML and
// JSON writers (bench/scenario/archive.hpp). Defaults are the member initialisers, nowhere else.
// The annotations say how a field is written (its range, its unit, names of an enum); the checks
// that span fields are `if (bad) a->Fail(key, message)` in the same Serialize (a reader throws at
// the key's file:line:column; writers ignore it).
//
// Only the standard library: a Serialize template in a fusion/ or sim/ header adds no dependency.
#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

namespace otsimu {

// Allowed interval for numbers (and for each element of Vec3 and number lists).
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  bool max_exclusive = false;

  static Range any() { return {}; }
  static Range at_least(double lo) { return {lo, std::numeric_limits<double>::infinity()}; }
  static Range greater_than(double lo) { return {lo, std::numeric_limits<double>::infinity(), true, false}; }
  static Range positive() { return greater_than(0.0); }  // > 0
  static Range at_most(double hi) { return {-std::numeric_limits<double>::infinity(), hi}; }
  static Range between(double lo, double hi) { return {lo, hi}; }  // closed [lo, hi]
  static Range above_up_to(double lo, double hi) { return {lo, hi, true, false}; }  // (lo, hi]

  bool contains(double v) const {
    if (std::isnan(v)) return false;
    if (min_exclusive ? !(v > min) : !(v >= min)) return false;
    if (max_exclusive ? !(v < max) : !(v <= max)) return false;
    return true;
  }
  // ">= 0", "> 0", "<= 1", "in [0, 1]", "in (0, 1]", or "" for any.
  std::string describe() const {
    const auto num = [](double v) {
      char buf[64];
      const auto res = std::to_chars(buf, buf + sizeof buf, v);  // shortest text that reads back
      return std::string(buf, res.ptr);
    };
    const bool has_min = std::isfinite(min);
    const bool has_max = std::isfinite(max);
    if (has_min && has_max)
      return std::string("in ") + (min_exclusive ? "(" : "[") + num(min) + ", " + num(max) + (max_exclusive ? ")" : "]");
    if (has_min) return std::string(min_exclusive ? "> " : ">= ") + num(min);
    if (has_max) return std::string(max_exclusive ? "< " : "<= ") + num(max);
    return "";
  }
};

template <class T>
struct OptionalInner {
  using type = T;
};
template <class U>
struct OptionalInner<std::optional<U>> {
  using type = U;
};

// A field's name, where it lives, and how it is written. The setters return annotated copies:
//   OTSIMU_NVP(clock_offset_s)  named "clock_offset_s"
//   NameValue("clock_offset_ms", &clock_offset_s).unit(1e-3, 1e3)   written in ms, stored in s
template <class T>
struct NameValue {
  using Inner = typename OptionalInner<T>::type;  // the value of an std::optional field
  using Choice = std::pair<std::string_view, Inner>;

  NameValue(std::string_view n, T* v) : name(n), value(v) {}

  std::string_view name;
  T* value;
  Range range{};                // numbers, and each element of Vec3 and number lists
  double stored_per_written = 1.0;  // stored = written * stored_per_written
  double written_per_stored = 0.0;  // written = stored * this (0: stored / stored_per_written)
  std::optional<double> none;   // the written value meaning "none" (stored as infinity): it, or any negative
  bool is_required = false;
  bool is_broadcast = false;    // a Vec3 that may also be written as one number for all three axes
  std::span<const Choice> choices;  // an enum's names
  const Inner* seed = nullptr;  // an std::optional field: the value it starts from when given
  std::string_view note;        // writers: a comment after the value (e.g. its unit)

  NameValue in(const Range& r) const { return with([&](NameValue& c) { c.range = r; }); }
  // Written in another unit: stored = written * to_stored; written = stored * to_written, or
  // stored / to_stored when to_written is 0.
  NameValue unit(double to_stored, double to_written = 0.0) const {
    return with([&](NameValue& c) {
      c.stored_per_written = to_stored;
      c.written_per_stored = to_written;
    });
  }
  NameValue none_as(double written) const { return with([&](NameValue& c) { c.none = written; }); }
  NameValue required() const { return with([](NameValue& c) { c.is_required = true; }); }
  NameValue broadcast() const { return with([](NameValue& c) { c.is_broadcast = true; }); }
  NameValue names(std::span<const Choice> n) const { return with([&](NameValue& c) { c.choices = n; }); }
  NameValue seeded(const Inner* s) const { return with([&](NameValue& c) { c.seed = s; }); }
  NameValue noted(std::string_view n) const { return with([&](NameValue& c) { c.note = n; }); }

  // The same annotations for another object of the field's (inner) type.
  template <class U>
  NameValue<U> rebind(U* v) const {
    NameValue<U> out(name, v);
    out.range = range;
    out.stored_per_written = stored_per_written;
    out.written_per_stored = written_per_stored;
    out.none = none;
    out.is_required = is_required;
    out.is_broadcast = is_broadcast;
    if constexpr (std::is_same_v<typename NameValue<U>::Choice, Choice>) out.choices = choices;
    out.note = note;
    return out;
  }

 private:
  template <class F>
  NameValue with(F&& f) const {
    NameValue c = *this;
    f(c);
    return c;
  }
};

template <class T>
NameValue<T> MakeNameValue(std::string_view name, T* value) {
  return NameValue<T>(name, value);
}

}  // namespace otsimu

// The field `x` under its own name.
#define OTSIMU_NVP(x) ::otsimu::MakeNameValue(#x, &(x))
