#pragma once
// Helpers shared by the two halves of the strict YAML code: config_node.cpp (loading) and
// yaml_strict.cpp (YamlReader). Not an interface.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "bench/scenario/yaml_strict.hpp"

namespace otsimu::yaml_detail {

[[noreturn]] void throw_at(const SourceLocation& where, const std::string& key_path, const std::string& message);
// "expected <expected>, got <the node>" at the node.
[[noreturn]] void type_error(const ConfigNode& n, const std::string& path, const std::string& expected);
std::string item_path(const std::string& path, std::size_t i);  // "path[i]"
// YAML plain scalars that are numbers: decimal integers and floats, optional sign, finite.
std::optional<double> parse_double(std::string_view text);

}  // namespace otsimu::yaml_detail
