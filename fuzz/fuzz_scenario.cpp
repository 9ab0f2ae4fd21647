// The scenario loader (bench/scenario/scenario.hpp: load_scenario, on top of bench/scenario/yaml_strict.hpp).
// Documented errors: otsimu::ConfigError only.
//
// Input: the scenario file, optionally followed by further files for `include:` and `kalibr:`,
// each after a line "#=== NAME" (NAME of [a-z0-9_] ending .yaml or .yml); the scenario is
// scenario.yaml, all in the harness's scratch directory.
#include <filesystem>
#include <string>
#include <vector>

#include "bench/scenario/scenario.hpp"
#include "bench/scenario/yaml_strict.hpp"
#include "fuzz/fuzz_common.hpp"

namespace {

bool valid_name(const std::string& n) {
  if (n.empty() || n.size() > 32) return false;
  for (char c : n)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '.')) return false;
  return n != "scenario.yaml" && (n.ends_with(".yaml") || n.ends_with(".yml")) && n.find("..") == std::string::npos;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace otsimu;
  static std::vector<std::filesystem::path> written;
  for (const auto& p : written) std::filesystem::remove(p);
  written.clear();

  const std::string_view text = fuzz::as_text(data, size);
  const std::string_view marker = "\n#=== ";
  std::size_t end = text.find(marker);
  written.push_back(fuzz::write_scratch("scenario", "scenario.yaml", text.substr(0, end)));
  while (end != std::string_view::npos) {
    const std::size_t name_start = end + marker.size();
    const std::size_t nl = text.find('\n', name_start);
    const std::string name(text.substr(name_start, nl == std::string_view::npos ? std::string_view::npos : nl - name_start));
    end = nl == std::string_view::npos ? nl : text.find(marker, nl);
    if (!valid_name(name) || nl == std::string_view::npos) continue;
    written.push_back(fuzz::write_scratch("scenario", name,
                                          text.substr(nl + 1, end == std::string_view::npos ? end : end - nl - 1)));
  }
  try {
    // At most 64 variants: a valid grid costs a read per variant by design (0.2 ms each, 4 ms
    // under the sanitizers), so the default 10 000 would make a slow unit of a valid input.
    const std::vector<bench::Scenario> s = bench::load_scenario(written.front(), {}, 64);
    if (s.empty()) fuzz::finding("load_scenario returned no scenario");
  } catch (const ConfigError&) {
  }
  return 0;
}
