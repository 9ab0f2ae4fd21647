// The JSON reader (bench/io/json.hpp: parse_json) of summary.json, calibration.json and baselines.
// Documented errors: otsimu::JsonParseError only. Contract checked: what parses writes back
// (json_pretty and json_compact) to text that parses to an equal value.
#include "bench/io/json.hpp"
#include "fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace otsimu;
  Json j;
  try {
    j = parse_json(fuzz::as_text(data, size), "input.json");
  } catch (const JsonParseError&) {
    return 0;
  }
  for (const bool pretty : {false, true}) {
    const std::string text = pretty ? json_pretty(j) : json_compact(j);
    Json back;
    try {
      back = parse_json(text, "dump");
    } catch (const JsonParseError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      fuzz::finding("json_pretty / json_compact wrote text parse_json rejects");
    }
    if (!(back == j)) fuzz::finding("parse_json(text(x)) != x");
  }
  return 0;
}
