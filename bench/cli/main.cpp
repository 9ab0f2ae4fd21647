// otsimu: the command line. Library code never prints or exits; this file maps what the
// commands throw onto messages on stderr and exit codes (cli_common.hpp).
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>

#include "bench/cli/cli_common.hpp"
#include "bench/cli/sweep_job.hpp"
#include "bench/io/json.hpp"
#include "bench/io/output_dir.hpp"
#include "bench/io/recording_io.hpp"
#include "bench/scenario/yaml_strict.hpp"
#include "sim/sensors/stream.hpp"
#include "sim/world.hpp"

using namespace otsimu;

int main(int argc, char** argv) {
  const std::unique_ptr<cli::Cli> cmds = cli::make_cli();
  try {
    const cli::Parsed parsed = cmds->parse(std::vector<std::string>(argv + std::min(argc, 1), argv + argc));
    std::cout << parsed.out;
    std::cerr << parsed.err;
    if (parsed.command.empty()) return parsed.exit_code;
    install_interrupt_handlers();
    return cmds->run(parsed.command);
  } catch (const cli::UsageError& e) {
    std::cerr << e.what() << "\n(see otsimu --help)\n";
    return cli::kExitUsage;
  } catch (const ConfigError& e) {
    std::cerr << "otsimu: error: " << e.what() << "\n";
    return cli::kExitUsage;
  } catch (const sensors::CsvError& e) {
    std::cerr << "otsimu: error: " << e.what() << "\n";
    return cli::kExitUsage;
  } catch (const recording::RecordingError& e) {
    std::cerr << "otsimu: error: " << e.what() << "\n";
    return cli::kExitUsage;
  } catch (const JsonParseError& e) {
    std::cerr << "otsimu: error: " << e.what() << "\n";
    return cli::kExitUsage;
  } catch (const OutputPathError& e) {
    std::cerr << "otsimu: error: --out: " << e.what() << "\n";
    return cli::kExitUsage;
  } catch (const cli::Interrupted&) {
    std::cerr << "otsimu: interrupted; the output folder was left as it was\n";
    return cli::kExitInterrupted;
  } catch (const std::invalid_argument& e) {
    std::cerr << "otsimu: error: " << e.what() << "\n";
    return cli::kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "otsimu: failed: " << e.what() << "\n";
    return cli::kExitRuntime;
  }
}
