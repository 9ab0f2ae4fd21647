#pragma once
// `otsimu characterise`'s outputs (bench/studies/characterise.hpp): characterised.yaml (the scenario
// fragment), characterise.json, the figure of the fits and the table on stdout.
#include <filesystem>
#include <string>

#include "bench/io/json.hpp"
#include "bench/report/plot.hpp"
#include "bench/studies/characterise.hpp"

namespace otsimu::bench {

// characterised.yaml: the written figures through the scenario's field lists (the YAML writer
// archive walks imu2, ots, occlusion and calibration; only the fitted keys are kept), each with
// "# +- sigma (1 sigma)" beside it, and a header naming the recording.
std::string characterised_yaml(const Characterisation& c);
// characterise.json: every figure (written or not) with its sigma and note, and the fits' data.
Json characterise_json(const Characterisation& c);
// Loads a scenario that includes `yaml` (from a temporary folder, removed after); throws what
// the scenario loader throws.
void check_fragment_loads(const std::string& yaml);
// Three panels: the Allan deviations with their fitted lines, the OTS noise against angular speed
// with the fitted line (and the rest figure), the time-offset cost curve.
void plot_characterise(const Characterisation& c, const std::filesystem::path& path, plot::FigureFormat format);
// A short table of the figures for stdout.
std::string characterise_table(const Characterisation& c);

}  // namespace otsimu::bench
