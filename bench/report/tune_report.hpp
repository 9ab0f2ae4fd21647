#pragma once
// The outputs of `otsimu tune` (bench/studies/tune.hpp): tuned.yaml (a scenario fragment with its
// provenance in comments), tune.json (settings, start / tuned / formula per variant, every
// evaluation), tune.png (the search's course) and the before/after table on stdout.
#include <filesystem>
#include <string>

#include "bench/io/json.hpp"
#include "bench/report/plot.hpp"
#include "bench/studies/tune.hpp"

namespace otsimu::bench {

// The tuned.yaml fragment; `command` is the command line as given (its header and tune.json's).
std::string tuned_yaml(const TuneProblem& problem, const TuneResult& r, const std::string& command);
Json tune_json(const TuneProblem& problem, const TuneResult& r, const std::string& command);
// Every evaluation's objective and the best so far, against the evaluation index.
void plot_tune(const TuneProblem& problem, const TuneResult& r, const std::filesystem::path& path,
               plot::FigureFormat format);
std::string tune_table(const TuneProblem& problem, const TuneResult& r);
// "tune eskf: 12/150 evaluations, best objective 1.234" (a progress line, with its newline).
std::string tune_progress_line(const std::string& filter, int done, int budget, double best);

}  // namespace otsimu::bench
