#pragma once
// The outputs of `otsimu pivot`: the text on stdout, pivot.json and pivot.yaml (the tip offset
// that `otsimu replay --tip` reads).
#include <string>

#include "bench/io/json.hpp"
#include "fusion/characterisation/pivot.hpp"

namespace otsimu::bench {

// The result in mm and deg, as printed (`file` is the recording's path, as given).
std::string pivot_text(const std::string& file, const characterisation::PivotResult& r);
Json pivot_json(const std::string& file, const characterisation::PivotResult& r);
std::string pivot_yaml(const std::string& file, const characterisation::PivotResult& r);

}  // namespace otsimu::bench
