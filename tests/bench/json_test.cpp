// What of bench/io/json.hpp is otsimu's own around nlohmann::ordered_json: the strict reader
// (positions, duplicate keys, UTF-8, depth), load_json_file's caps, and the writers' guarantees
// (exact numbers, null for non-finite, key order, U+FFFD for bytes that are not UTF-8).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <unistd.h>

#include "bench/io/json.hpp"

using namespace otsimu;

namespace {

template <class F>
JsonParseError parse_error(F&& f) {
  try {
    f();
  } catch (const JsonParseError& e) {
    return e;
  }
  FAIL("no JsonParseError thrown");
  throw std::logic_error("unreachable");
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("otsimu_json_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir / name;
}

}  // namespace

TEST_CASE("Parse errors carry source line and column", "[json]") {
  // Line 3 is `  "b": x`; x is its 8th character.
  JsonParseError e = parse_error([] { parse_json("{\n  \"a\": 1,\n  \"b\": x\n}", "base.json"); });
  CHECK(e.source() == "base.json");
  CHECK(e.line() == 3);
  CHECK(e.column() == 8);
  CHECK(std::string(e.what()).rfind("base.json:3:8: syntax error while parsing value - invalid literal", 0) == 0);
  // No "[json.exception...]" prefix nor nlohmann's own position in the message.
  CHECK(e.message().find("json.exception") == std::string::npos);
  CHECK(e.message().find("line") == std::string::npos);

  e = parse_error([] { parse_json("[1, 2,]"); });  // trailing comma: ']' at column 7
  CHECK(e.line() == 1);
  CHECK(e.column() == 7);
  e = parse_error([] { parse_json("{\"a\": 1,}"); });
  CHECK(e.column() == 9);
  e = parse_error([] { parse_json("// comment\n1"); });
  CHECK(e.column() == 1);
  e = parse_error([] { parse_json("NaN"); });
  CHECK(e.column() == 1);
  e = parse_error([] { parse_json("1 2"); });
  CHECK(e.column() == 3);
  e = parse_error([] { parse_json("012"); });  // leading zero: the "12" after "0"
  CHECK(e.column() == 3);
  e = parse_error([] { parse_json("[1e999]"); });
  CHECK(e.message() == "number overflow parsing '1e999'");
  e = parse_error([] { parse_json(""); });
  CHECK(e.line() == 1);
  CHECK(e.column() == 1);
  e = parse_error([] { parse_json("\xEF\xBB\xBF{}"); });
  CHECK(e.message() == "a byte order mark before the JSON value");
}

TEST_CASE("Duplicate keys are refused at the key", "[json]") {
  JsonParseError e = parse_error([] { parse_json("{\"a\": 1, \"a\": 2}"); });
  CHECK(e.message() == "duplicate key \"a\"");
  CHECK(e.column() == 10);
  // Nested, on another line, with escaped quotes in the key.
  e = parse_error([] { parse_json("{\"o\": {\"x\\\"y\": 1,\n  \"x\\\"y\": 2}}", "b.json"); });
  CHECK(e.message() == "duplicate key \"x\"y\"");
  CHECK(e.line() == 2);
  CHECK(e.column() == 3);
  // The same key in two objects is fine.
  CHECK(parse_json(R"([{"a": 1}, {"a": 2}])").size() == 2);
}

TEST_CASE("Large objects: duplicates refused and members kept in order as in small ones", "[json]") {
  // Past 32 members the reader also keeps the keys in a hash set (hostile objects of millions of
  // keys), and appends without a search: the same errors and the same object.
  std::string text = "{";
  for (int i = 0; i < 50; ++i)
    text.append("\"k").append(std::to_string(i)).append("\": ").append(std::to_string(i)).append(",\n");
  JsonParseError e = parse_error([&] { parse_json(text + "\"k3\": 0}", "big.json"); });
  CHECK(e.message() == "duplicate key \"k3\"");
  CHECK(e.line() == 51);
  CHECK(e.column() == 1);
  e = parse_error([&] { parse_json(text + "\"k49\": 0}", "big.json"); });
  CHECK(e.message() == "duplicate key \"k49\"");
  // An object nested inside a large one gets its own keys; the large one's continue after it.
  const Json j = parse_json(text + "\"o\": {\"k3\": 1, \"k4\": 2}, \"k50\": 50}");
  REQUIRE(j.size() == 52);
  int i = 0;
  for (const auto& [key, value] : j.items()) {
    if (key == "o") {
      CHECK(value == Json::object({{"k3", 1}, {"k4", 2}}));
      continue;
    }
    CHECK(key == std::string("k").append(std::to_string(i)));  // not "k" + ...: a false -Wrestrict in g++ 12
    CHECK(value == i);
    ++i;
  }
  CHECK(j.at("k50") == 50);
  CHECK_THROWS_AS(parse_json(text + "\"o\": {}, \"o\": 1}"), JsonParseError);
}

TEST_CASE("Text that is not UTF-8 is a parse error naming where (RFC 8259 section 8.1)", "[json]") {
  // Found by fuzz/fuzz_json: a key with the bytes 9c 96 must not parse.
  JsonParseError e = parse_error([] { parse_json("{\n \"\x9c\x96" "as\": 1}", "b.json"); });
  CHECK(e.line() == 2);
  CHECK(e.column() == 3);
  CHECK(e.message() == "a string that is not UTF-8 (byte 0x9c)");
  // A sequence cut short is named by its first byte.
  e = parse_error([] { parse_json("[\"ok \xc3\xa9, cut \xc3\"]"); });
  CHECK(e.column() == 14);
  CHECK(e.message() == "a string that is not UTF-8 (byte 0xc3)");
  e = parse_error([] { parse_json("\"\xc3"); });  // cut by the end of the text
  CHECK(e.column() == 2);
  CHECK(e.message() == "a string that is not UTF-8 (byte 0xc3)");
  // A lone continuation byte after a valid sequence is named itself.
  e = parse_error([] { parse_json("[\"\xc3\xa9\x80\"]"); });
  CHECK(e.column() == 5);
  CHECK(e.message() == "a string that is not UTF-8 (byte 0x80)");
  // Overlong and surrogate encodings are not UTF-8 either, nor is an unpaired \u surrogate.
  CHECK_THROWS_AS(parse_json("\"\xc0\xaf\""), JsonParseError);
  CHECK_THROWS_AS(parse_json("\"\xed\xa0\x80\""), JsonParseError);
  CHECK_THROWS_AS(parse_json(R"("\ud800")"), JsonParseError);
  CHECK(parse_json("\"\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80\"").get<std::string>() ==
        "\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80");
  CHECK(parse_json(R"("\u00e9\ud83d\ude00\/")").get<std::string>() == "\xc3\xa9\xf0\x9f\x98\x80/");
}

TEST_CASE("Nesting deeper than 256 is refused", "[json]") {
  CHECK_NOTHROW(parse_json(std::string(256, '[') + std::string(256, ']')));
  const JsonParseError e = parse_error([] { parse_json(std::string(100000, '[')); });
  CHECK(e.message() == "nesting deeper than 256");
  CHECK(e.column() == 257);
}

TEST_CASE("Doubles round-trip exactly through the text written", "[json]") {
  std::vector<double> values = {0.1, 1.0 / 3.0, -2.5e-7, 1e-300, 5e-324, std::numeric_limits<double>::max(),
                                -0.0, 123456789.123456789, 0.0193, 1.0, 1e21};
  std::mt19937_64 rng(12345);
  for (int i = 0; i < 5000; ++i) {
    // Random bit patterns cover every exponent; skip NaN/inf.
    std::uint64_t bits = rng();
    double d;
    std::memcpy(&d, &bits, sizeof d);
    if (std::isfinite(d)) values.push_back(d);
  }
  for (const double d : values) {
    for (const std::string& text : {json_compact(Json(d)), json_pretty(Json::array({d}))}) {
      INFO(text);
      const Json back = parse_json(text);
      CHECK(same_bits((back.is_array() ? back.at(0) : back).get<double>(), d));
    }
  }
  CHECK(json_compact(Json(0.1)) == "0.1");
  CHECK(json_compact(Json(-0.0)) == "-0.0");
  CHECK(json_compact(Json(1.0)) == "1.0");  // an integral double stays a double
  CHECK(json_number(0.1) == "0.1");         // the shortest text, for YAML
  CHECK(json_number(-0.0) == "-0");
  CHECK(json_number(1e21) == "1e+21");
  CHECK(json_number(std::nan("")) == "null");
}

TEST_CASE("Non-finite numbers are written as null and integers stay exact", "[json]") {
  Json j = Json::object();
  j["nan"] = std::nan("");
  j["inf"] = std::numeric_limits<double>::infinity();
  j["i64min"] = std::numeric_limits<std::int64_t>::min();
  j["u64max"] = std::numeric_limits<std::uint64_t>::max();
  j["size"] = std::size_t{3};
  CHECK(json_compact(j) ==
        R"({"nan":null,"inf":null,"i64min":-9223372036854775808,"u64max":18446744073709551615,"size":3})");
  const Json back = parse_json(json_pretty(j));
  CHECK(back.at("i64min").get<std::int64_t>() == std::numeric_limits<std::int64_t>::min());
  CHECK(back.at("u64max").get<std::uint64_t>() == std::numeric_limits<std::uint64_t>::max());
  CHECK(back.at("nan").is_null());
  CHECK(back.at("size").is_number_integer());
  const Json big = parse_json("18446744073709551616");  // past uint64: a double
  CHECK(big.is_number_float());
}

TEST_CASE("Objects keep insertion order and the pretty text has a 2-space indent", "[json]") {
  Json j = Json::object();
  j["scenario"] = "table4";
  j["runs"] = 100;
  j["rate"]["mean"] = 0.0123;
  j["vec"] = Json(std::vector<double>{1, 2.5});
  j["empty"] = Json::array();
  j["runs"] = 200;  // replaced in place: keeps its position
  CHECK(json_pretty(j) ==
        "{\n"
        "  \"scenario\": \"table4\",\n"
        "  \"runs\": 200,\n"
        "  \"rate\": {\n"
        "    \"mean\": 0.0123\n"
        "  },\n"
        "  \"vec\": [\n"
        "    1.0,\n"
        "    2.5\n"
        "  ],\n"
        "  \"empty\": []\n"
        "}");
  CHECK(parse_json(json_pretty(j)) == j);
  CHECK(parse_json(json_compact(j)) == j);
  CHECK(json_find(j, "runs") == &j.at("runs"));
  CHECK(json_find(j, "nope") == nullptr);
  CHECK(json_find(Json(1), "runs") == nullptr);
}

TEST_CASE("Bytes that are not UTF-8 are written as U+FFFD and the text stays valid JSON", "[json]") {
  // A file name in Latin-1 must not lose a finished run's results.
  Json j = Json::object();
  j["scenarios"][0]["file"] = std::string("a\xff" "b.csv");
  j["o"][std::string("k\xc3")] = 1;
  for (const std::string& text : {json_pretty(j), json_compact(j)}) {
    CHECK(text.find("a\xEF\xBF\xBD" "b.csv") != std::string::npos);
    CHECK(text.find("\"k\xEF\xBF\xBD\"") != std::string::npos);
    CHECK(text.find('\xff') == std::string::npos);
    const Json back = parse_json(text, "written");
    CHECK(back.at("scenarios").at(0).at("file") == "a\xEF\xBF\xBD" "b.csv");
  }
  // Valid sequences of 2, 3 and 4 bytes are written as they are; control characters escaped.
  const std::string ok = "\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80";
  CHECK(json_compact(Json(ok)) == "\"" + ok + "\"");
  CHECK(json_compact(Json(std::string("a\"b\\c\n\x01"))) == R"("a\"b\\c\n\u0001")");
}

TEST_CASE("load_json_file reads regular files only and names the file", "[json]") {
  const auto good = scratch("good.json");
  std::ofstream(good) << "{\"a\": [1, 2]}\n";
  CHECK(load_json_file(good).at("a").size() == 2);

  const auto bad = scratch("bad.json");
  std::ofstream(bad) << "{\"a\": 1,\n \"a\": 2}\n";
  JsonParseError e = parse_error([&] { load_json_file(bad); });
  CHECK(e.source() == bad.string());
  CHECK(e.line() == 2);

  e = parse_error([] { load_json_file("/nonexistent/otsimu/b.json"); });
  CHECK(e.line() == 0);
  CHECK(e.source() == "/nonexistent/otsimu/b.json");
  CHECK(std::string(e.what()).rfind("/nonexistent/otsimu/b.json: cannot read file: ", 0) == 0);
  e = parse_error([] { load_json_file(std::filesystem::temp_directory_path()); });
  CHECK(e.message() == "cannot read file: is a directory");
  e = parse_error([] { load_json_file("/dev/zero"); });
  CHECK(e.message() == "cannot read file: not a regular file");

  const auto huge = scratch("huge.json");
  { std::ofstream create(huge); }
  std::filesystem::resize_file(huge, (std::uintmax_t{64} << 20) + 1);  // sparse
  e = parse_error([&] { load_json_file(huge); });
  CHECK(e.message() == "cannot read file: larger than the 64 MiB limit");
  std::filesystem::remove_all(good.parent_path());
}
