#pragma once
// `otsimu trocar`'s outputs (bench/studies/trocar.hpp): summary.json, runs.csv, the table on
// stdout, the figure of tip error against time through the window; and the pivot replay's.
#include <filesystem>
#include <string>

#include "bench/io/json.hpp"
#include "bench/report/plot.hpp"
#include "bench/studies/trocar.hpp"

namespace otsimu::bench {

// Per method: tip error at the window's end (RMS and p95 over runs), through the window (RMS and
// p95 over runs and time), predicted 1 sigma (sqrt of the mean trace of the tip covariance) beside
// the measured RMS, the mean tip NEES (3 dof) at the end and through the window with the 95 %
// band of a mean of N chi2(3) draws, the orientation error at the end; the port after the visible
// phase; the targets, met or not.
Json trocar_summary(const TrocarStudy& study, const std::string& source, const Json& effective);
std::string trocar_table(const Json& summary);
std::string trocar_runs_csv(const TrocarStudy& study);
void trocar_plot(const TrocarStudy& study, const std::filesystem::path& path, plot::FigureFormat format);

Json pivot_replay_json(const PivotReplay& r);
std::string pivot_replay_text(const PivotReplay& r);

}  // namespace otsimu::bench
