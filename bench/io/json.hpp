#pragma once
// JSON for summary.json, calibration.json, the shard headers and the `--check BASELINE.json`
// regression baselines: nlohmann::ordered_json, with the strict reader and the writers otsimu's
// files go through.
//
//   Json j = Json::object();
//   j["scenario"] = "table4_5s";
//   j["runs"] = 100;
//   j["divergence_deg_s"]["mean"] = 0.0123;          // creates the nested object
//   j["rates"].push_back(0.1);                        // a null becomes an array on push_back
//   std::string text = json_pretty(j);                // 2-space indent, insertion order
//   Json back = parse_json(text, "summary.json");     // JsonParseError with line:column
//
// Object keys keep their insertion order (ordered_json), so output is deterministic. Integers
// stay exact (int64 / uint64); doubles are written by nlohmann's Grisu2 as text that reads back
// to the same double (integral ones with ".0"); NaN and infinities are written as null.
//
// Read with parse_json / load_json_file, not Json::parse (which accepts duplicate keys), and
// write with json_pretty / json_compact, not j.dump() (which throws on a string that is not
// UTF-8; they write U+FFFD for its bad bytes). In a document read from a file, index arrays with at(i): operator[] does not
// check bounds.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace otsimu {

using Json = nlohmann::ordered_json;

// A parse error; what() is "source:line:column: message" (1-based; line 0 when the file could
// not be read, and then no line:column).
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

// Strict RFC 8259 parsing: no comments, no trailing commas, no NaN, no byte order mark, no
// duplicate keys, no bytes that are not UTF-8, no nesting deeper than 256. Errors carry
// `source_name`, line and column.
Json parse_json(std::string_view text, const std::string& source_name = "<string>");
// Reads and parses a regular file of at most 64 MiB; a file that cannot be read is a
// JsonParseError naming it (line 0).
Json load_json_file(const std::filesystem::path& path);

// Pretty text: 2-space indent, one array element or object member per line, no final newline.
std::string json_pretty(const Json& j);
// Compact text on one line (fingerprints, cache keys, shard headers, messages).
std::string json_compact(const Json& j);

// The text of a nlohmann exception without its "[json.exception.type_error.302] " prefix, as in
// "type must be number, but is string" (an access to a key of the wrong type, at() of a key
// that is not there).
std::string json_error_text(const Json::exception& e);

// The member `key` of an object; nullptr if absent or `j` is not an object.
const Json* json_find(const Json& j, std::string_view key);

// Shortest round-trip text of a finite double ("0.1", "1e-07", "-0"); "null" for NaN/inf.
// For text that is not JSON (the YAML fragments tune writes).
std::string json_number(double d);

}  // namespace otsimu
