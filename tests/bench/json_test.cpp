#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>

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

}  // namespace

TEST_CASE("Strings are escaped as RFC 8259 requires", "[json]") {
  // Quote, backslash, the short escapes, other control characters as \u00XX; UTF-8 unchanged.
  const std::string s = std::string("a\"b\\c/\n\t\r\b\f") + '\x01' + "\x7f" + "\xc3\xa9";
  CHECK(Json(s).dump() == "\"a\\\"b\\\\c/\\n\\t\\r\\b\\f\\u0001\\u007f\xc3\xa9\"");
  CHECK(Json::parse(Json(s).dump()).as_string() == s);
  // \u escapes decode to UTF-8, surrogate pairs included (U+1F600 is F0 9F 98 80).
  CHECK(Json::parse(R"("\u00e9\ud83d\ude00\/")").as_string() == "\xc3\xa9\xf0\x9f\x98\x80/");
}

TEST_CASE("Doubles round-trip exactly through their shortest text", "[json]") {
  std::vector<double> values = {0.1,
                                1.0 / 3.0,
                                -2.5e-7,
                                1e-300,
                                5e-324,  // smallest denormal
                                std::numeric_limits<double>::max(),
                                -0.0,
                                123456789.123456789,
                                0.0193};
  std::mt19937_64 rng(12345);
  for (int i = 0; i < 2000; ++i) {
    // Random bit patterns cover every exponent; skip NaN/inf.
    std::uint64_t bits = rng();
    double d;
    std::memcpy(&d, &bits, sizeof d);
    if (std::isfinite(d)) values.push_back(d);
  }
  for (const double d : values) {
    const std::string text = Json(d).dump();
    const double back = Json::parse(text).as_double();
    INFO(text);
    CHECK(same_bits(back, d));
  }
  CHECK(json_number(0.1) == "0.1");
  CHECK(json_number(-0.0) == "-0");
  CHECK(json_number(1e21) == "1e+21");
}

TEST_CASE("Non-finite numbers are written as null, and integers stay exact", "[json]") {
  Json j = Json::object();
  j["nan"] = std::nan("");
  j["inf"] = std::numeric_limits<double>::infinity();
  j["i64min"] = std::numeric_limits<std::int64_t>::min();
  j["u64max"] = std::numeric_limits<std::uint64_t>::max();
  j["size"] = std::size_t{3};
  CHECK(j.dump(0) ==
        R"({"nan":null,"inf":null,"i64min":-9223372036854775808,"u64max":18446744073709551615,"size":3})");
  const Json back = Json::parse(j.dump());
  CHECK(back.at("i64min").as_int() == std::numeric_limits<std::int64_t>::min());
  CHECK(back.at("u64max").as_uint() == std::numeric_limits<std::uint64_t>::max());
  CHECK(back.at("nan").is_null());
  CHECK(back.at("size").is_integer());
}

TEST_CASE("Objects keep insertion order and pretty printing is deterministic", "[json]") {
  Json j = Json::object();
  j["scenario"] = "table4";
  j["runs"] = 100;
  j["rate"]["mean"] = 0.0123;
  j["rate"]["p95"] = 0.02;
  j["vec"] = Json::array_of(std::vector<double>{1, 2.5, 3});
  j["empty"] = Json::array();
  j["list"].push_back(Json::object());
  j["list"][0]["a"] = true;
  j["runs"] = 200;  // replaced in place: keeps its position
  CHECK(j.dump() ==
        "{\n"
        "  \"scenario\": \"table4\",\n"
        "  \"runs\": 200,\n"
        "  \"rate\": {\n"
        "    \"mean\": 0.0123,\n"
        "    \"p95\": 0.02\n"
        "  },\n"
        "  \"vec\": [1, 2.5, 3],\n"
        "  \"empty\": [],\n"
        "  \"list\": [\n"
        "    {\n"
        "      \"a\": true\n"
        "    }\n"
        "  ]\n"
        "}");
  CHECK(Json::parse(j.dump()) == j);
  CHECK(Json::parse(j.dump(0)) == j);
  CHECK(j.erase("empty"));
  CHECK_FALSE(j.contains("empty"));
  CHECK_THROWS_AS(j.at("nope"), std::out_of_range);
  CHECK_THROWS_AS(j.at("scenario").as_double(), std::invalid_argument);
}

TEST_CASE("Parse errors carry line and column", "[json]") {
  // Line 3 is `  "b": x`; x is its 8th character.
  JsonParseError e = parse_error([] { Json::parse("{\n  \"a\": 1,\n  \"b\": x\n}", "base.json"); });
  CHECK(e.line() == 3);
  CHECK(e.column() == 8);
  CHECK(std::string(e.what()) == "base.json:3:8: expected a value, got 'x'");

  e = parse_error([] { Json::parse("[1, 2,]"); });  // trailing comma: ']' at column 7
  CHECK(e.column() == 7);
  e = parse_error([] { Json::parse("{\"a\": 1 \"b\": 2}"); });
  CHECK(e.message() == "expected ',' or '}' in an object, got '\"'");
  e = parse_error([] { Json::parse("{\"a\": 1, \"a\": 2}"); });
  CHECK(e.message() == "duplicate key \"a\"");
  CHECK(e.column() == 10);
  e = parse_error([] { Json::parse("\"abc"); });
  CHECK(e.message() == "unterminated string");
  e = parse_error([] { Json::parse("012"); });
  CHECK(e.message() == "leading zero in a number");
  e = parse_error([] { Json::parse("1 2"); });
  CHECK(e.message() == "unexpected '2' after the JSON value");
  e = parse_error([] { Json::parse("NaN"); });
  CHECK(e.line() == 1);
  e = parse_error([] { Json::parse("[1e999]"); });
  CHECK(e.column() == 2);
  e = parse_error([] { Json::parse(""); });
  CHECK(e.message() == "expected a value, got end of input");
  e = parse_error([] { Json::load_file("/nonexistent/otsimu/b.json"); });
  CHECK(e.line() == 0);
  CHECK(e.source() == "/nonexistent/otsimu/b.json");
}

TEST_CASE("Parsed numbers: integers, doubles, negative zero", "[json]") {
  const Json j = Json::parse(R"([0, -0, 1.5, -3, 1e2, 18446744073709551615, 1e-400])");
  CHECK(j[0].is_integer());
  CHECK(j[1].is_number());
  CHECK(std::signbit(j[1].as_double()));  // "-0" keeps its sign
  CHECK(j[2].as_double() == 1.5);
  CHECK(j[3].as_int() == -3);
  CHECK_FALSE(j[4].is_integer());
  CHECK(j[4].as_int() == 100);  // an integral double converts
  CHECK(j[5].as_uint() == std::numeric_limits<std::uint64_t>::max());
  CHECK(j[6].as_double() == 0.0);  // underflow reads as zero
  CHECK(Json(1) == Json(1.0));
}

TEST_CASE("Strings that are not UTF-8 are written as valid UTF-8", "[json]") {
  // Latin-1, a lone continuation byte, a cut sequence, an overlong and a surrogate: U+FFFD each.
  CHECK(Json(std::string("a\xff" "b")).dump() == "\"a\\ufffdb\"");
  CHECK(Json(std::string("\x80")).dump() == "\"\\ufffd\"");
  CHECK(Json(std::string("\xc3")).dump() == "\"\\ufffd\"");
  CHECK(Json(std::string("\xc0\xaf")).dump() == "\"\\ufffd\\ufffd\"");
  CHECK(Json(std::string("\xed\xa0\x80")).dump() == "\"\\ufffd\\ufffd\\ufffd\"");
  // Valid sequences of 2, 3 and 4 bytes stay as they are, and everything parses back.
  const std::string ok = "\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80";
  CHECK(Json(ok).dump() == "\"" + ok + "\"");
  CHECK(Json::parse(Json(std::string("x\xff")).dump()).as_string() == "x\xef\xbf\xbd");
}

TEST_CASE("Text that is not UTF-8 is a parse error naming where (RFC 8259 section 8.1)", "[json]") {
  // Found by fuzz/fuzz_json: a key with the bytes 9c 96 parsed, then dumped as U+FFFD, so the
  // document read back was another one. Strict parsing refuses it at the first bad byte.
  JsonParseError e = parse_error([] { Json::parse("{\n \"\x9c\x96" "as\": 1}", "b.json"); });
  CHECK(e.line() == 2);
  CHECK(e.column() == 3);
  CHECK(e.message() == "a string that is not UTF-8 (byte 0x9c)");
  e = parse_error([] { Json::parse("[\"ok \xc3\xa9, cut \xc3\"]"); });
  CHECK(e.column() == 14);
  CHECK(e.message() == "a string that is not UTF-8 (byte 0xc3)");
  // Overlong and surrogate encodings are not UTF-8 either.
  CHECK_THROWS_AS(Json::parse("\"\xc0\xaf\""), JsonParseError);
  CHECK_THROWS_AS(Json::parse("\"\xed\xa0\x80\""), JsonParseError);
  CHECK(Json::parse("\"\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80\"").as_string() ==
        "\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80");
}
