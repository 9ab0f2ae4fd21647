#pragma once
// A small JSON DOM with a writer and a strict reader, for summary.json, calibration.json and the
// `--check BASELINE.json` regression baselines.
//
//   Json j = Json::object();
//   j["scenario"] = "table4_5s";
//   j["runs"] = 100;
//   j["divergence_deg_s"]["mean"] = 0.0123;          // creates the nested object
//   j["rates"].push_back(0.1);                        // a null becomes an array on push_back
//   std::string text = j.dump();                      // pretty, 2-space indent, insertion order
//   Json back = Json::parse(text, "summary.json");    // JsonParseError with line:column
//
// Numbers keep integers exact (int64 / uint64) and print doubles with the shortest text that
// round-trips (std::to_chars); NaN and infinities are written as null. Object keys keep their
// insertion order, so output is deterministic.
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace otsimu {

// A parse error; what() is "source:line:column: message" (1-based).
class JsonParseError : public std::runtime_error {
 public:
  JsonParseError(std::string source, int line, int column, std::string message);
  const std::string& source() const { return source_; }
  int line() const { return line_; }
  int column() const { return column_; }
  const std::string& message() const { return message_; }

 private:
  std::string source_;
  int line_;
  int column_;
  std::string message_;
};

class Json {
 public:
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };
  using Member = std::pair<std::string, Json>;

  Json() = default;  // null
  Json(std::nullptr_t) {}
  Json(bool b) : type_(Type::kBool), bool_(b) {}
  Json(double d) : type_(Type::kNumber), num_kind_(NumKind::kDouble), double_(d) {}
  Json(float f) : Json(static_cast<double>(f)) {}
  // Any integer type (int, std::size_t, std::int64_t, ...) is stored exactly.
  template <class I>
    requires(std::is_integral_v<I> && !std::is_same_v<I, bool>)
  Json(I i) : type_(Type::kNumber) {
    if constexpr (std::is_signed_v<I>) {
      set_int(static_cast<std::int64_t>(i));
    } else {
      set_uint(static_cast<std::uint64_t>(i));
    }
  }
  Json(const char* s) : type_(Type::kString), string_(s) {}
  Json(std::string s) : type_(Type::kString), string_(std::move(s)) {}
  Json(std::string_view s) : type_(Type::kString), string_(s) {}

  static Json array();
  static Json object();
  // An array of numbers from any range of arithmetic values (e.g. std::vector<double>).
  template <class Range>
  static Json array_of(const Range& values) {
    Json a = array();
    for (const auto& v : values) a.push_back(Json(v));
    return a;
  }

  Type type() const { return type_; }
  bool is_null() const { return type_ == Type::kNull; }
  bool is_bool() const { return type_ == Type::kBool; }
  bool is_number() const { return type_ == Type::kNumber; }
  bool is_integer() const { return type_ == Type::kNumber && num_kind_ != NumKind::kDouble; }
  bool is_string() const { return type_ == Type::kString; }
  bool is_array() const { return type_ == Type::kArray; }
  bool is_object() const { return type_ == Type::kObject; }
  static const char* type_name(Type t);  // "null", "bool", "number", ...

  // Typed access; the wrong type throws std::invalid_argument naming the actual type.
  bool as_bool() const;
  double as_double() const;      // any number (integers converted)
  std::int64_t as_int() const;   // an integer number that fits int64 (a double that is integral
                                 // and in range also converts)
  std::uint64_t as_uint() const; // a non-negative integer
  const std::string& as_string() const;

  // Arrays. push_back on a null turns it into an array.
  Json& push_back(Json value);
  const std::vector<Json>& elements() const;  // throws unless an array
  const Json& operator[](std::size_t i) const;  // throws std::out_of_range
  Json& operator[](std::size_t i);
  std::size_t size() const;  // elements of an array or members of an object; 0 otherwise

  // Objects. operator[] on a missing key appends it (a null becomes an object first); assigning
  // to an existing key replaces its value in place, so the key keeps its position.
  Json& operator[](std::string_view key);
  const Json& at(std::string_view key) const;  // throws std::out_of_range naming the key
  const Json* find(std::string_view key) const;  // nullptr if absent or not an object
  bool contains(std::string_view key) const { return find(key) != nullptr; }
  bool erase(std::string_view key);
  const std::vector<Member>& members() const;  // throws unless an object

  // Text. indent > 0: pretty printed with that many spaces per level, short arrays of scalars on
  // one line; indent == 0: compact. Ends without a newline.
  std::string dump(int indent = 2) const;
  // Strict RFC 8259 parsing (no comments, no trailing commas, no duplicate keys, no NaN, no
  // bytes that are not UTF-8). Errors carry `source_name`, line and column.
  static Json parse(std::string_view text, const std::string& source_name = "<string>");
  // Reads and parses a file; a missing file is a JsonParseError naming it (line 0).
  static Json load_file(const std::filesystem::path& path);

  // Deep equality; numbers compare by value (1 == 1.0), objects compare member order too.
  friend bool operator==(const Json& a, const Json& b);

 private:
  enum class NumKind { kInt, kUInt, kDouble };
  void set_int(std::int64_t i) {
    num_kind_ = NumKind::kInt;
    int_ = i;
  }
  void set_uint(std::uint64_t u);

  Type type_ = Type::kNull;
  NumKind num_kind_ = NumKind::kInt;
  bool bool_ = false;
  double double_ = 0.0;
  std::int64_t int_ = 0;
  std::uint64_t uint_ = 0;
  std::string string_;
  std::vector<Json> elements_;
  std::vector<Member> members_;

  friend class JsonParser;
  friend class JsonWriter;
};

// Appends `s` to `out` as a JSON string literal (quotes, escapes; UTF-8 passes through).
void append_json_string(std::string& out, std::string_view s);
// Shortest round-trip text of a finite double ("0.1", "1e-07", "-0"); "null" for NaN/inf.
std::string json_number(double d);

}  // namespace otsimu
