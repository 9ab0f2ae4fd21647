#pragma once
// A small declarative argument parser for `otsimu <command> ...`. No printing and no exit: parse()
// returns the values or that help was asked for; bad usage throws UsageError, whose message
// starts with the command ("otsimu bench: --runs expects a positive integer, got 'x'") and which
// the CLI maps to exit code 2.
//
//   cli::CommandSet cmds("otsimu", "Optical tracking + IMU fusion testbed.");
//   cli::Command& bench = cmds.add("bench", "Monte Carlo benchmark of the filters");
//   bench.positional("SCENARIO", "scenario YAML files").one_or_more();
//   bench.option("out", "DIR", "output folder").required().short_name('o');
//   bench.option("runs", "N", "Monte Carlo runs per scenario").integer(1).default_value("100");
//   bench.option("occlude", "S:E", "extra occlusion window [s]").repeated().check(parse_window);
//   bench.flag("quiet", "no progress on stderr");
//
//   const cli::Invocation inv = cmds.parse(argc, argv);   // throws cli::UsageError
//   if (inv.help) { std::cout << inv.help_text; return 0; }
//   if (inv.command == "bench") { auto runs = inv.args.get_int("runs"); ... }
//
// Syntax: `--name VALUE` or `--name=VALUE`, `-x VALUE` for a short name, `--` ends options, a
// value after an option is taken as is (so `--offset -1` works), `-` alone is a positional.
// `--help`/`-h` anywhere gives the command's help; `otsimu --help`, `otsimu help [COMMAND]` and a
// bare `otsimu` give the overview.
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace otsimu::cli {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The name in `candidates` closest to `name` by edit distance (case-insensitive), if it is close
// enough to be a plausible typo; used for "did you mean" hints here and in yaml_strict.
std::optional<std::string> closest_match(std::string_view name,
                                         std::span<const std::string> candidates);

enum class ValueType { kString, kInteger, kNumber, kChoice };

// One declared option or positional. The setters return *this for chaining.
class Option {
 public:
  Option& required();                         // must be given (options) / at least one (lists)
  Option& repeated();                         // option may be given many times; get_all()
  Option& short_name(char c);                 // -c
  Option& default_value(std::string value);   // parsed and checked like user input; in help
  Option& integer(std::int64_t min = std::numeric_limits<std::int64_t>::min(),
                  std::int64_t max = std::numeric_limits<std::int64_t>::max());
  // A finite number in [min, max], or (min, max] with min_exclusive.
  Option& number(double min = -std::numeric_limits<double>::infinity(),
                 double max = std::numeric_limits<double>::infinity(), bool min_exclusive = false);
  Option& choices(std::vector<std::string> names);
  // Extra validation: return "" if fine, else what the value should be, e.g.
  // "expects START:END in seconds with START < END" (the parser adds "got '...'").
  Option& check(std::function<std::string(std::string_view)> validator);
  // Positionals only: how many values.
  Option& optional();     // zero or one
  Option& one_or_more();  // SCENARIO...
  Option& zero_or_more();

  // Introspection (for help and parsing).
  const std::string& name() const { return name_; }
  std::string display() const;  // "--runs N", "-o, --out DIR", "SCENARIO..."
  // "a positive integer", "an integer in [1, 64]", "a number > 0", "one of {a, b}", "a value".
  std::string expectation() const;

 private:
  friend class Command;
  enum class Kind { kOption, kFlag, kPositional };
  Kind kind_ = Kind::kOption;
  std::string name_, metavar_, help_;
  char short_ = 0;
  bool required_ = false, repeated_ = false;
  std::size_t min_count_ = 1, max_count_ = 1;  // positionals
  std::optional<std::string> default_;
  ValueType type_ = ValueType::kString;
  std::int64_t imin_ = 0, imax_ = 0;
  double dmin_ = 0, dmax_ = 0;
  bool dmin_exclusive_ = false;
  std::vector<std::string> choices_;
  std::function<std::string(std::string_view)> check_;
};

// Parsed values of one command. Asking for a name that was not declared is a std::logic_error
// (a bug in the CLI, not the user's fault).
class Args {
 public:
  bool flag(std::string_view name) const;
  bool has(std::string_view name) const;  // given on the command line (not just defaulted)
  // The value (given or default). std::logic_error if neither exists.
  const std::string& get(std::string_view name) const;
  std::optional<std::string> maybe(std::string_view name) const;
  std::int64_t get_int(std::string_view name) const;  // options declared integer()
  double get_double(std::string_view name) const;     // options declared number() or integer()
  // All values of a repeated option or a list positional (the default if none were given).
  const std::vector<std::string>& get_all(std::string_view name) const;

 private:
  friend class Command;
  std::map<std::string, std::vector<std::string>, std::less<>> values_;
  std::map<std::string, bool, std::less<>> given_;
  std::vector<std::string> declared_;
  static const std::vector<std::string> kEmpty;
};

class Command {
 public:
  // `program` is the prefix of messages and the usage line, e.g. "otsimu bench".
  Command(std::string program, std::string summary);

  // Declarations. Names are given without dashes; duplicate names are a std::logic_error.
  Option& option(std::string name, std::string metavar, std::string help);
  Option& flag(std::string name, std::string help);
  Option& positional(std::string name, std::string help);
  Command& description(std::string text);  // paragraph under the usage line
  Command& epilog(std::string text);       // e.g. examples, after the options

  // Throws UsageError on bad usage. If --help/-h is present, returns with help == true and no
  // further checks.
  struct Result {
    bool help = false;
    Args args;
  };
  Result parse(std::span<const std::string> argv) const;

  // Generated help: usage line, description, arguments, options with defaults, epilog. Wrapped
  // to 80 columns.
  std::string help() const;
  std::string usage() const;  // "usage: otsimu bench [options] SCENARIO..."
  const std::string& program() const { return program_; }
  const std::string& summary() const { return summary_; }

 private:
  [[noreturn]] void fail(const std::string& message) const;
  std::string validate(const Option& o, const std::string& value) const;  // "" if fine
  const Option* find_long(std::string_view name) const;
  const Option* find_short(char c) const;

  std::string program_, summary_, description_, epilog_;
  std::deque<Option> options_;  // deque: references handed out stay valid
};

struct Invocation {
  std::string command;    // empty for the overview help
  bool help = false;      // print help_text to stdout and exit 0
  std::string help_text;
  Args args;
};

// The `otsimu` front: a program with subcommands.
class CommandSet {
 public:
  CommandSet(std::string program, std::string description);
  Command& add(std::string name, std::string summary);  // program name "otsimu NAME"
  // argv[0] is the program path and is skipped.
  Invocation parse(int argc, const char* const* argv) const;
  Invocation parse(std::span<const std::string> args) const;  // without argv[0]
  std::string help() const;  // overview: usage and the list of commands
  const Command* find(std::string_view name) const;

 private:
  std::string program_, description_;
  std::deque<std::pair<std::string, Command>> commands_;
};

}  // namespace otsimu::cli
