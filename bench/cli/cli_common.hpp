#pragma once
// Shared pieces of the `otsimu` commands: exit codes, progress on stderr, scenario lists.
#include <filesystem>
#include <string>
#include <vector>

#include "bench/io/json.hpp"
#include "bench/report/regression_check.hpp"
#include "bench/cli/cli_app.hpp"
#include "bench/report/plot.hpp"
#include "bench/scenario/scenario.hpp"

namespace otsimu::cli {

// Exit codes of every command.
inline constexpr int kExitOk = 0;
inline constexpr int kExitCheckFailed = 1;  // a regression check found a worse figure
inline constexpr int kExitUsage = 2;        // bad arguments or a bad scenario / input file
inline constexpr int kExitRuntime = 3;      // the simulation or an output failed
inline constexpr int kExitInterrupted = 130;

// Thrown by a command when Ctrl-C stopped it (the output folder is left as it was).
struct Interrupted {};

// Progress lines on stderr: "\r"-updated on a terminal, a line per 10 % otherwise.
class Progress {
 public:
  // Lines read "WHAT: DONE/TOTAL UNIT".
  Progress(std::string what, int total, bool quiet, std::string unit = "runs");
  void update(int done);
  void finish(const std::string& tail = "");

 private:
  std::string what_;
  std::string unit_;
  int total_;
  bool quiet_, tty_;
  int last_decile_ = -1;
};

// The SCENARIO file's variant selected by --variant (0-based, file order); a UsageError naming
// `command` when it is out of range.
bench::Scenario selected_variant(const Args& args, const std::string& command);

// bench::nan_figures as warnings on stderr (`bench`, `replay`): a NaN figure never passes
// without a word.
void warn_nan_figures(const Json& summary, const std::string& command);

// --figures png|pdf|svg (default png): the file format of every figure a command writes.
void add_figures_option(CLI::App& command);
plot::FigureFormat figures_format(const Args& args);

// SCENARIO arguments: files, or folders whose *.yaml files are taken in name order.
std::vector<std::filesystem::path> expand_scenarios(const std::vector<std::string>& args);

int run_simulate(const Args& args);
int run_calibrate(const Args& args);
int run_bench(const Args& args);
int run_tune(const Args& args);
int run_render(const Args& args);
int run_replay(const Args& args);
int run_allan(const Args& args);
int run_pivot(const Args& args);
int run_twin(const Args& args);
int run_characterise(const Args& args);
int run_trocar(const Args& args);

void add_simulate(Cli& cmds);
void add_calibrate(Cli& cmds);
void add_bench(Cli& cmds);
void add_tune(Cli& cmds);
void add_render(Cli& cmds);
void add_replay(Cli& cmds);
void add_allan(Cli& cmds);
void add_pivot(Cli& cmds);
void add_twin(Cli& cmds);
void add_characterise(Cli& cmds);
void add_trocar(Cli& cmds);

}  // namespace otsimu::cli
