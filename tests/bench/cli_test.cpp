// The command line: the real declarations of every command (make_cli) parsed without running
// anything. CLI11 does the parsing; what is tested here is what is ours: the "did you mean" hints,
// the messages that start with the command and end with its usage line, the exit codes, help,
// values that look like options, defaults, repeated options, choices and ranges.
#include <catch2/catch.hpp>

#include <algorithm>
#include <optional>
#include <random>
#include <string_view>

#include "bench/cli/cli_app.hpp"
#include "bench/io/did_you_mean.hpp"

using namespace otsimu;

namespace {

struct Outcome {
  cli::Parsed parsed;
  std::unique_ptr<cli::Cli> cli;
};

Outcome parse(std::vector<std::string> argv) {
  Outcome o;
  o.cli = cli::make_cli();
  o.parsed = o.cli->parse(argv);
  return o;
}

// The message of a usage error (exit code 2), first line only.
std::string usage_error(std::vector<std::string> argv) {
  const Outcome o = parse(std::move(argv));
  CHECK(o.parsed.exit_code == 2);
  CHECK(o.parsed.command.empty());
  CHECK(o.parsed.out.empty());
  return o.parsed.err.substr(0, o.parsed.err.find('\n'));
}

}  // namespace

TEST_CASE("Options and positionals reach the command as given", "[cli]") {
  const Outcome o = parse({"bench", "a.yaml", "--out", "res", "b.yaml", "--runs=20", "--quiet", "c.yaml"});
  REQUIRE(o.parsed.exit_code == 0);
  REQUIRE(o.parsed.command == "bench");
  const cli::Args a = o.cli->args("bench");
  CHECK(a.get_all("SCENARIO") == std::vector<std::string>{"a.yaml", "b.yaml", "c.yaml"});
  CHECK(a.get("out") == "res");
  CHECK(a.get_int("runs") == 20);
  CHECK(a.has("runs"));
  CHECK(a.flag("quiet"));
  CHECK_FALSE(a.flag("no-plots"));
  CHECK_FALSE(a.has("check"));
  CHECK(a.get_double("tolerance") == 0.2);  // the default
  CHECK_FALSE(a.has("tolerance"));
  CHECK_THROWS_AS(a.get("no-such-option"), std::logic_error);
}

TEST_CASE("An optional positional takes its value when given", "[cli]") {
  const Outcome given = parse({"calibrate", "s.yaml", "--run", "0", "--out", "o"});
  REQUIRE(given.parsed.exit_code == 0);
  CHECK(given.cli->args("calibrate").get_all("SCENARIO") == std::vector<std::string>{"s.yaml"});
  const Outcome absent = parse({"calibrate", "--out", "o"});
  REQUIRE(absent.parsed.exit_code == 0);
  CHECK_FALSE(absent.cli->args("calibrate").has("SCENARIO"));
  CHECK(usage_error({"calibrate", "a.yaml", "b.yaml", "--out", "o"}) == "otsimu calibrate: unexpected argument 'b.yaml'");
}

TEST_CASE("A negative number is taken as a value and repeated options keep every value", "[cli]") {
  const Outcome o = parse({"replay", "--imu", "i.csv", "--ots", "o.csv", "--filter", "eskf", "--time-offset", "-1.5",
                           "--occlude", "1:2", "--occlude=3:4", "-o", "out"});
  REQUIRE(o.parsed.exit_code == 0);
  const cli::Args a = o.cli->args("replay");
  CHECK(a.get_double("time-offset") == -1.5);
  CHECK(a.get_all("occlude") == std::vector<std::string>{"1:2", "3:4"});
  CHECK(a.get("out") == "out");
  CHECK(a.get("format") == "otsimu");
}

TEST_CASE("Usage errors name the command the option and the value", "[cli]") {
  CHECK(usage_error({"bench", "a.yaml", "--out", "o", "--runs", "x"}) ==
        "otsimu bench: --runs expects an integer in [1, 1000000], got 'x'");
  CHECK(usage_error({"bench", "a.yaml", "--out", "o", "--runs", "0"}) ==
        "otsimu bench: --runs expects an integer in [1, 1000000], got '0'");
  CHECK(usage_error({"bench", "a.yaml", "--out", "o", "--tolerance", "-1"}) ==
        "otsimu bench: --tolerance expects a number in [0, 100], got '-1'");
  CHECK(usage_error({"replay", "--filter", "eskf", "--out", "o", "--format", "cvs"}) ==
        "otsimu replay: --format expects one of {otsimu, csv, poses}, got 'cvs'; did you mean 'csv'?");
  CHECK(usage_error({"replay", "--filter", "eskf", "--out", "o", "--occlude", "2:1"}).rfind(
            "otsimu replay: --occlude expects START:END", 0) == 0);
  CHECK(usage_error({"bench", "--out", "o"}) == "otsimu bench: missing SCENARIO");
  CHECK(usage_error({"bench", "a.yaml"}) == "otsimu bench: missing required option --out DIR");
  CHECK(usage_error({"tune", "a.yaml", "--out", "o"}) == "otsimu tune: missing required option --filter NAME");
  CHECK(usage_error({"bench", "a.yaml", "--out", "o", "--quiet=1"}) == "otsimu bench: --quiet is a flag and takes no value");
  CHECK(usage_error({"bench", "a.yaml", "--out", "o", "--out", "p"}) == "otsimu bench: --out given more than once");
  CHECK(usage_error({"bench", "a.yaml", "--out", "o", "--runs"}) == "otsimu bench: --runs expects a value (N)");
  CHECK(usage_error({"simulate", "a.yaml", "b.yaml", "--out", "o"}) == "otsimu simulate: unexpected argument 'b.yaml'");
}

TEST_CASE("An unknown option or command gets a did-you-mean hint", "[cli]") {
  CHECK(usage_error({"bench", "a.yaml", "--out", "o", "--rnus", "3"}) ==
        "otsimu bench: unknown option '--rnus'; did you mean '--runs'?");
  CHECK(usage_error({"bench", "a.yaml", "--out", "o", "--thread=3"}) ==
        "otsimu bench: unknown option '--thread'; did you mean '--threads'?");
  CHECK(usage_error({"bench", "a.yaml", "--out", "o", "--zzzzzz"}) == "otsimu bench: unknown option '--zzzzzz'");
  CHECK(usage_error({"benhc", "a.yaml"}) == "otsimu: unknown command 'benhc'; did you mean 'bench'?");
  CHECK(usage_error({"frobnicate"}) == "otsimu: unknown command 'frobnicate'");
  CHECK(usage_error({"--runs", "3"}) == "otsimu: expected a command before '--runs'");
}

TEST_CASE("A usage error ends with the command's usage line", "[cli]") {
  const Outcome o = parse({"bench", "a.yaml", "--runs", "x", "--out", "o"});
  CHECK(o.parsed.exit_code == 2);
  CHECK(o.parsed.err.find("\nusage: otsimu bench --out DIR [options] SCENARIO...\n") != std::string::npos);
  CHECK(o.parsed.err.find("(see otsimu bench --help)") != std::string::npos);
}

TEST_CASE("Help is text to print with exit code 0", "[cli]") {
  for (const auto& argv : std::vector<std::vector<std::string>>{{}, {"--help"}, {"-h"}, {"help"}}) {
    const Outcome o = parse(argv);
    CHECK(o.parsed.exit_code == 0);
    CHECK(o.parsed.command.empty());
    CHECK(o.parsed.out.find("bench") != std::string::npos);
    CHECK(o.parsed.out.find("replay") != std::string::npos);
  }
  for (const auto& argv : std::vector<std::vector<std::string>>{
           {"bench", "--help"}, {"bench", "-h"}, {"help", "bench"}, {"bench", "--runs", "x", "--help"}}) {
    const Outcome o = parse(argv);
    CHECK(o.parsed.exit_code == 0);
    CHECK(o.parsed.command.empty());
    CHECK(o.parsed.err.empty());
    CHECK(o.parsed.out.find("otsimu bench") != std::string::npos);
    CHECK(o.parsed.out.find("--tolerance") != std::string::npos);
    CHECK(o.parsed.out.find("0.2") != std::string::npos);  // defaults are shown
  }
  const Outcome tune = parse({"tune", "--help"});
  CHECK(tune.parsed.out.find("usage: otsimu tune --out DIR --filter NAME [options] SCENARIO...\n") == 0);
  CHECK(tune.parsed.out.find("the filter to tune (one of {paper, eskf, gyro})") != std::string::npos);
  CHECK(parse({"help", "nope"}).parsed.exit_code == 2);
}

namespace {
namespace reference {

// closest_match as it was before it skipped candidates by length (a full matrix for every
// candidate): the oracle for the test below.
char lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }
std::size_t edit_distance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1, 0));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i)
    for (std::size_t j = 1; j <= m; ++j) {
      d[i][j] =
          std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1)});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) && lower(a[i - 2]) == lower(b[j - 1]))
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[n][m];
}
bool starts_with_ci(std::string_view s, std::string_view p) {
  if (p.size() > s.size()) return false;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (lower(s[i]) != lower(p[i])) return false;
  return true;
}
std::optional<std::string> closest_match(std::string_view name, const std::vector<std::string>& candidates) {
  std::optional<std::string> best;
  std::size_t best_d = 0;
  for (const std::string& c : candidates) {
    std::size_t d = edit_distance(name, c);
    const std::size_t longer = std::max(name.size(), c.size()), shorter = std::min(name.size(), c.size());
    const bool prefix = shorter >= 3 && (starts_with_ci(c, name) || starts_with_ci(name, c));
    const bool close = d <= std::max<std::size_t>(2, longer / 3) && d < shorter;
    if (!close && !prefix) continue;
    if (prefix) d = std::min(d, longer - shorter);
    if (!best || d < best_d) {
      best = c;
      best_d = d;
    }
  }
  return best;
}

}  // namespace reference
}  // namespace

TEST_CASE("closest_match gives the full edit-distance search's answer on random names", "[cli]") {
  // Short names over a four-letter alphabet (either case) make typos, prefixes and transpositions
  // common; the lengths reach the edges of the length test (a third of the longer name).
  std::mt19937 rng(7);
  const auto word = [&](std::size_t max_len) {
    std::string w(std::uniform_int_distribution<std::size_t>(0, max_len)(rng), 'a');
    for (char& c : w) c = "abcdABCD_"[std::uniform_int_distribution<int>(0, 8)(rng)];
    return w;
  };
  int hints = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    std::vector<std::string> candidates;
    for (int k = 0; k < 6; ++k) candidates.push_back(word(14));
    const std::string name = trial % 3 == 0 ? candidates[0].substr(0, candidates[0].size() / 2) + word(4) : word(14);
    const std::optional<std::string> want = reference::closest_match(name, candidates);
    INFO("name '" << name << "'");
    CHECK(closest_match(name, candidates) == want);
    hints += want.has_value();
  }
  CHECK(hints > 400);  // the comparison covers names that get a hint, not only names that do not
}

TEST_CASE("closest_match suggests plausible typos only", "[cli]") {
  const std::vector<std::string> keys = {"fle_rms_mm", "latency_s", "runs", "rate_hz"};
  CHECK(closest_match("fle_rms", keys) == "fle_rms_mm");  // missing unit suffix
  CHECK(closest_match("latency_ms", keys) == "latency_s");
  CHECK(closest_match("rnus", keys) == "runs");  // transposition
  CHECK(closest_match("RATE_HZ", keys) == "rate_hz");  // case
  CHECK_FALSE(closest_match("gravity", keys).has_value());
  CHECK_FALSE(closest_match("x", keys).has_value());
}
