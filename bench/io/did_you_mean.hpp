#pragma once
// "Did you mean" hints: the closest of the known names to a mistyped one. Used for unknown
// commands and options (bench/cli), unknown scenario keys (scenario/yaml_strict.cpp) and unknown
// tuning parameters (studies/tune.cpp).
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace otsimu {

// The name in `candidates` closest to `name` by edit distance (case-insensitive), if it is close
// enough to be a plausible typo.
std::optional<std::string> closest_match(std::string_view name, std::span<const std::string> candidates);

namespace cli {
using otsimu::closest_match;  // the callers' old spelling, cli::closest_match
}  // namespace cli

}  // namespace otsimu
