// otsimu: the command line. Library code never prints or exits; this file maps what the
// commands throw onto messages on stderr and exit codes (cli_common.hpp).
#include <cstdio>
#include <iostream>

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
  cli::CommandSet cmds("otsimu",
                       "Simulation testbed for tracking a surgical instrument through optical-marker occlusion:\n"
                       "OTS + IMU fusion in MuJoCo, benchmarked against the paper of Oh et al.");
  cli::add_simulate(cmds);
  cli::add_calibrate(cmds);
  cli::add_bench(cmds);
  cli::add_sweep(cmds);
  cli::add_merge(cmds);
  cli::add_tune(cmds);
  cli::add_render(cmds);
  cli::add_replay(cmds);
  cli::add_allan(cmds);
  cli::add_pivot(cmds);
  try {
    const cli::Invocation inv = cmds.parse(argc, argv);
    if (inv.help) {
      std::cout << inv.help_text;
      return cli::kExitOk;
    }
    install_interrupt_handlers();
    if (inv.command == "simulate") return cli::run_simulate(inv.args);
    if (inv.command == "calibrate") return cli::run_calibrate(inv.args);
    if (inv.command == "bench") return cli::run_bench(inv.args);
    if (inv.command == "sweep") return cli::run_sweep(inv.args);
    if (inv.command == "merge") return cli::run_merge(inv.args);
    if (inv.command == "tune") return cli::run_tune(inv.args);
    if (inv.command == "render") return cli::run_render(inv.args);
    if (inv.command == "replay") return cli::run_replay(inv.args);
    if (inv.command == "allan") return cli::run_allan(inv.args);
    if (inv.command == "pivot") return cli::run_pivot(inv.args);
    std::cerr << cmds.help();
    return cli::kExitUsage;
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
