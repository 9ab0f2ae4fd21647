#pragma once
// The `otsimu` command line on CLI11. Each cmd_*.cpp declares its options on a CLI::App with
// CLI11's own calls (add_option, add_flag, required, default_str, check) and the checks below,
// whose messages name the option and the value ("--runs expects a positive integer, got 'x'").
// What CLI11 lacks is here: "did you mean" hints for an unknown command or option, the messages
// that start with the command ("otsimu bench: ..."), the exit codes, `otsimu help [COMMAND]`.
//
//   CLI::App& c = cli.add("bench", "Monte Carlo benchmark", run_bench);
//   positionals(c, "SCENARIO", "scenario YAML files", 1, kMany);
//   c.add_option("-o,--out", "output folder")->type_name("DIR")->required();
//   c.add_option("--runs", "Monte Carlo runs")->type_name("N")->check(integer(1, 1000000));
//   flag(c, "--quiet", "no progress on stderr");
//
// run_bench(const Args&) then reads args.get("out"), args.get_int("runs"), args.flag("quiet").
#include <CLI/CLI.hpp>

#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace otsimu::cli {

// Bad usage found by a command after parsing (e.g. --variant out of range); exit code 2. The
// message starts with the command: "otsimu simulate: --variant 3 is out of range: ...".
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The parsed values of one command, read by option name without dashes ("runs") or by the
// positional's name ("SCENARIO"). Asking for a name that was not declared is a std::logic_error
// (a bug in the CLI, not the user's fault).
class Args {
 public:
  explicit Args(const CLI::App* app = nullptr) : app_(app) {}
  bool flag(std::string_view name) const;
  bool has(std::string_view name) const;  // given on the command line (not just defaulted)
  // The value (given, else the default). std::logic_error if neither exists.
  std::string get(std::string_view name) const;
  std::optional<std::string> maybe(std::string_view name) const;
  std::int64_t get_int(std::string_view name) const;  // options checked with integer()
  double get_double(std::string_view name) const;     // options checked with number() or integer()
  // All values of a repeated option or a list positional (the default if none were given).
  std::vector<std::string> get_all(std::string_view name) const;

 private:
  const CLI::Option* find(std::string_view name) const;
  const CLI::App* app_;
};

inline constexpr int kMany = -1;

// Checks, as CLI11 validators. Their message is "expects ..., got 'VALUE'"; CLI11 puts the option's
// name in front.
CLI::Validator integer(std::int64_t min = std::numeric_limits<std::int64_t>::min(),
                       std::int64_t max = std::numeric_limits<std::int64_t>::max());
// A finite number in [min, max], or (min, max] with min_exclusive.
CLI::Validator number(double min = -std::numeric_limits<double>::infinity(),
                      double max = std::numeric_limits<double>::infinity(), bool min_exclusive = false);
CLI::Validator choices(std::vector<std::string> names);  // with a "did you mean" hint
// `problem` returns "" if the value is fine, else what it should be ("expects START:END ...").
CLI::Validator check(std::function<std::string(std::string_view)> problem);

// Declarations CLI11 spells awkwardly. A flag takes no value (`--quiet=1` is an error).
CLI::Option* flag(CLI::App& app, const std::string& names, const std::string& help);
// A positional taking min..max values (max kMany: no limit); lists must be declared last.
CLI::Option* positionals(CLI::App& app, const std::string& name, const std::string& help, int min, int max);
// Help text under the options: a default value, the choices, "(repeatable)" for an option that may
// be given many times (TakeAll).
CLI::Option* repeated(CLI::Option* o);

// How a command line ended without running a command, or which command to run.
struct Parsed {
  int exit_code = 0;      // 0 and command empty: help was printed to `out`
  std::string command;    // the command to run (exit_code 0)
  std::string out, err;   // help text; the usage message (exit code 2)
};

// The `otsimu` program: its commands, their declarations and what runs them.
class Cli {
 public:
  using Runner = std::function<int(const Args&)>;
  Cli(std::string program, std::string description);
  // A command "otsimu NAME"; `run` is called with its parsed values.
  CLI::App& add(const std::string& name, const std::string& summary, Runner run);
  // Parses without running anything; after exit_code 0 with a command, args() holds its values.
  Parsed parse(const std::vector<std::string>& argv);  // without argv[0]
  Args args(const std::string& command) const;
  int run(const std::string& command) const;  // the runner of a parsed command
  std::string help() const;                   // the overview
  std::string help(const std::string& command) const;
  std::string usage(const std::string& command) const;

 private:
  std::string unknown_command(const std::string& name) const;
  std::string usage_message(const std::string& command, const std::string& message) const;
  std::string program_;
  CLI::App app_;
  std::vector<std::string> names_;
  std::map<std::string, std::string> summaries_;  // the overview's line per command
  std::map<std::string, Runner> runners_;
};

// The full `otsimu` with every command declared (main.cpp, and the tests of the declarations).
std::unique_ptr<Cli> make_cli();

}  // namespace otsimu::cli
