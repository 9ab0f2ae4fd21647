#include <catch2/catch.hpp>

#include "bench/cli/cli_args.hpp"

using namespace otsimu;
using cli::UsageError;

namespace {

// "S:E" with S < E, both numbers.
std::string check_window(std::string_view v) {
  const std::size_t colon = v.find(':');
  const std::string bad = "expects START:END in seconds with START < END";
  if (colon == std::string_view::npos) return bad;
  try {
    const double s = std::stod(std::string(v.substr(0, colon)));
    const double e = std::stod(std::string(v.substr(colon + 1)));
    return s < e ? "" : bad;
  } catch (const std::exception&) {
    return bad;
  }
}

cli::CommandSet make_cli() {
  cli::CommandSet cmds("otsimu", "Optical tracking + IMU fusion testbed.");
  cli::Command& bench = cmds.add("bench", "Monte Carlo benchmark of the filters");
  bench.positional("SCENARIO", "scenario YAML files").one_or_more();
  bench.option("out", "DIR", "output folder").required().short_name('o');
  bench.option("runs", "N", "Monte Carlo runs per scenario").integer(1).default_value("100");
  bench.option("threads", "K", "worker threads").integer(1, 256).default_value("1");
  bench.option("variant", "K", "filter variant").choices({"paper", "eskf", "gyro"});
  bench.option("offset", "S", "time offset [s]").number();
  bench.option("occlude", "S:E", "extra occlusion window [s]").repeated().check(check_window);
  bench.flag("quiet", "no progress on stderr").short_name('q');
  bench.epilog("Example:\n  otsimu bench scenarios/table4.yaml --out out/t4");
  cli::Command& sim = cmds.add("simulate", "write the sample streams of a scenario");
  sim.positional("SCENARIO", "scenario YAML file");
  sim.option("out", "DIR", "output folder").required();
  return cmds;
}

cli::Invocation run(const cli::CommandSet& cmds, std::vector<std::string> args) {
  return cmds.parse(args);
}

std::string usage_error(const cli::CommandSet& cmds, std::vector<std::string> args) {
  try {
    cmds.parse(args);
  } catch (const UsageError& e) {
    return e.what();
  }
  FAIL("no UsageError thrown");
  return "";
}

}  // namespace

TEST_CASE("Positionals, options, flags, defaults and repeated options", "[cli_args]") {
  const auto cmds = make_cli();
  const auto inv = run(cmds, {"bench", "a.yaml", "--out", "res", "b.yaml", "--runs=20", "-q",
                              "--occlude", "1:6", "--occlude=8:9", "--offset", "-1.5"});
  CHECK(inv.command == "bench");
  CHECK_FALSE(inv.help);
  const cli::Args& a = inv.args;
  CHECK(a.get_all("SCENARIO") == std::vector<std::string>{"a.yaml", "b.yaml"});
  CHECK(a.get("out") == "res");
  CHECK(a.get_int("runs") == 20);
  CHECK(a.has("runs"));
  CHECK(a.get_int("threads") == 1);  // the default
  CHECK_FALSE(a.has("threads"));
  CHECK(a.flag("quiet"));
  CHECK(a.get_all("occlude") == std::vector<std::string>{"1:6", "8:9"});
  CHECK(a.get_double("offset") == -1.5);  // a value after an option may start with '-'
  CHECK_FALSE(a.maybe("variant").has_value());
  CHECK_THROWS_AS(a.get("nope"), std::logic_error);  // undeclared: a bug in the CLI

  const auto inv2 = run(cmds, {"bench", "-o", "res", "--", "--weird-name.yaml"});
  CHECK(inv2.args.get("SCENARIO") == "--weird-name.yaml");
  CHECK_FALSE(inv2.args.flag("quiet"));
}

TEST_CASE("Usage errors name the command, the option and the value", "[cli_args]") {
  const auto cmds = make_cli();
  CHECK(usage_error(cmds, {"bench", "a.yaml", "--out", "d", "--runs", "x"}) ==
        "otsimu bench: --runs expects a positive integer, got 'x'");
  CHECK(usage_error(cmds, {"bench", "a.yaml", "--out", "d", "--runs", "0"}) ==
        "otsimu bench: --runs expects a positive integer, got '0'");
  CHECK(usage_error(cmds, {"bench", "a.yaml", "--out", "d", "--threads", "1000"}) ==
        "otsimu bench: --threads expects an integer in [1, 256], got '1000'");
  CHECK(usage_error(cmds, {"bench", "a.yaml", "--out", "d", "--rnus", "3"}) ==
        "otsimu bench: unknown option '--rnus'; did you mean '--runs'?");
  CHECK(usage_error(cmds, {"bench", "a.yaml", "--out"}) == "otsimu bench: --out expects DIR");
  CHECK(usage_error(cmds, {"bench", "--out", "d"}) == "otsimu bench: missing SCENARIO");
  CHECK(usage_error(cmds, {"bench", "a.yaml"}) ==
        "otsimu bench: missing required option --out DIR");
  CHECK(usage_error(cmds, {"bench", "a.yaml", "--out", "d", "--quiet=1"}) ==
        "otsimu bench: --quiet is a flag and takes no value");
  CHECK(usage_error(cmds, {"bench", "a.yaml", "--out", "d", "--out", "e"}) ==
        "otsimu bench: --out given more than once");
  CHECK(usage_error(cmds, {"bench", "a.yaml", "--out", "d", "--variant", "ekf"}) ==
        "otsimu bench: --variant expects one of {paper, eskf, gyro}, got 'ekf'; did you mean "
        "'eskf'?");
  CHECK(usage_error(cmds, {"bench", "a.yaml", "--out", "d", "--occlude", "6:1"}) ==
        "otsimu bench: --occlude expects START:END in seconds with START < END, got '6:1'");
  CHECK(usage_error(cmds, {"bench", "a.yaml", "--out", "d", "--offset", "nan"}) ==
        "otsimu bench: --offset expects a number, got 'nan'");
  CHECK(usage_error(cmds, {"simulate", "a.yaml", "b.yaml", "--out", "d"}) ==
        "otsimu simulate: unexpected argument 'b.yaml'");
  CHECK(usage_error(cmds, {"bnech"}) == "otsimu: unknown command 'bnech'; did you mean 'bench'?");
  CHECK(usage_error(cmds, {"bench", "a.yaml", "-x"}) == "otsimu bench: unknown option '-x'");
}

TEST_CASE("Help is generated from the declarations and returned, not printed", "[cli_args]") {
  const auto cmds = make_cli();
  // --help wins even over missing required arguments.
  const auto inv = run(cmds, {"bench", "--help"});
  CHECK(inv.help);
  CHECK(inv.command == "bench");
  const std::string& h = inv.help_text;
  CHECK(h.rfind("usage: otsimu bench --out DIR [options] SCENARIO...\n", 0) == 0);
  CHECK(h.find("Monte Carlo benchmark of the filters") != std::string::npos);
  CHECK(h.find("  SCENARIO...") != std::string::npos);
  CHECK(h.find("-o, --out DIR") != std::string::npos);
  CHECK(h.find("(required)") != std::string::npos);
  CHECK(h.find("Monte Carlo runs per scenario (default: 100)") != std::string::npos);
  CHECK(h.find("(one of {paper, eskf, gyro})") != std::string::npos);
  CHECK(h.find("(repeatable)") != std::string::npos);
  CHECK(h.find("-h, --help") != std::string::npos);
  CHECK(h.find("  otsimu bench scenarios/table4.yaml --out out/t4\n") != std::string::npos);
  for (std::size_t start = 0, end; (end = h.find('\n', start)) != std::string::npos; start = end + 1) {
    CHECK(end - start <= 80);  // wrapped to 80 columns
  }
  CHECK(run(cmds, {"help", "simulate"}).help_text == cmds.find("simulate")->help());

  for (const auto& args : {std::vector<std::string>{}, std::vector<std::string>{"--help"},
                           std::vector<std::string>{"help"}}) {
    const auto overview = run(cmds, args);
    CHECK(overview.help);
    CHECK(overview.command.empty());
    CHECK(overview.help_text.find("  bench") != std::string::npos);
    CHECK(overview.help_text.find("  simulate") != std::string::npos);
  }
}

TEST_CASE("closest_match suggests plausible typos only", "[cli_args]") {
  const std::vector<std::string> keys = {"fle_rms_mm", "latency_s", "rate_hz", "runs"};
  CHECK(cli::closest_match("fle_rms", keys) == "fle_rms_mm");   // missing unit suffix
  CHECK(cli::closest_match("latency_ms", keys) == "latency_s");
  CHECK(cli::closest_match("rnus", keys) == "runs");            // transposition
  CHECK(cli::closest_match("RATE_HZ", keys) == "rate_hz");      // case
  CHECK_FALSE(cli::closest_match("gravity", keys).has_value());
  CHECK_FALSE(cli::closest_match("x", keys).has_value());
}
