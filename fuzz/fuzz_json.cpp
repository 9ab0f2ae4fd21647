// The JSON reader (bench/io/json.hpp: Json::parse) of summary.json, calibration.json and baselines.
// Documented errors: otsimu::JsonParseError only. Contract checked: what parses writes back
// (pretty and compact) to text that parses to an equal value.
#include "bench/io/json.hpp"
#include "fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace otsimu;
  Json j;
  try {
    j = Json::parse(fuzz::as_text(data, size), "input.json");
  } catch (const JsonParseError&) {
    return 0;
  }
  for (int indent : {0, 2}) {
    const std::string text = j.dump(indent);
    Json back;
    try {
      back = Json::parse(text, "dump");
    } catch (const JsonParseError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      fuzz::finding("Json::dump wrote text Json::parse rejects");
    }
    if (!(back == j)) fuzz::finding("Json::parse(dump(x)) != x");
  }
  return 0;
}
