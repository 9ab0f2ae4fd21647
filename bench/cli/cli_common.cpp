#include "bench/cli/cli_common.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "bench/cli/sweep_job.hpp"
#include "bench/scenario/yaml_strict.hpp"

namespace otsimu::cli {

std::unique_ptr<Cli> make_cli() {
  auto cmds = std::make_unique<Cli>(
      "otsimu",
      "Simulation testbed for tracking a surgical instrument through optical-marker occlusion:\n"
      "OTS + IMU fusion in MuJoCo, benchmarked against the paper of Oh et al.");
  add_simulate(*cmds);
  add_calibrate(*cmds);
  add_bench(*cmds);
  add_sweep(*cmds);
  add_merge(*cmds);
  add_tune(*cmds);
  add_render(*cmds);
  add_replay(*cmds);
  add_twin(*cmds);
  add_allan(*cmds);
  add_pivot(*cmds);
  add_characterise(*cmds);
  add_trocar(*cmds);
  return cmds;
}

Progress::Progress(std::string what, int total, bool quiet, std::string unit)
    : what_(std::move(what)), unit_(std::move(unit)), total_(total), quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {}

void Progress::update(int done) {
  if (quiet_ || total_ <= 0) return;
  if (tty_) {
    std::fprintf(stderr, "\r%s: %d/%d %s", what_.c_str(), done, total_, unit_.c_str());
    std::fflush(stderr);
    return;
  }
  const int decile = done * 10 / total_;
  if (decile != last_decile_ && (decile % 5 == 0 || done == total_)) {
    std::fprintf(stderr, "%s: %d/%d %s\n", what_.c_str(), done, total_, unit_.c_str());
    last_decile_ = decile;
  }
}

void Progress::finish(const std::string& tail) {
  if (quiet_) return;
  if (tty_) std::fprintf(stderr, "\r%s: %d/%d %s%s\n", what_.c_str(), total_, total_, unit_.c_str(), tail.c_str());
  else if (!tail.empty()) std::fprintf(stderr, "%s:%s\n", what_.c_str(), tail.c_str());
}

bench::Scenario selected_variant(const Args& args, const std::string& command) {
  std::vector<bench::Scenario> variants = bench::load_scenario(args.get("SCENARIO"));
  const auto k = static_cast<std::size_t>(args.get_int("variant"));
  if (k >= variants.size())
    throw UsageError("otsimu " + command + ": --variant " + std::to_string(k) + " is out of range: the scenario has " +
                     std::to_string(variants.size()) + " variant(s)");
  return std::move(variants[k]);
}

std::vector<std::filesystem::path> expand_scenarios(const std::vector<std::string>& args) {
  std::vector<std::filesystem::path> out;
  for (const std::string& a : args) {
    const std::filesystem::path p(a);
    // Non-throwing: a symlink loop or an unreadable path is the loader's "cannot read file" (exit 2).
    std::error_code ec;
    if (std::filesystem::is_directory(p, ec)) {
      std::vector<std::filesystem::path> files;
      auto it = std::filesystem::directory_iterator(p, ec);
      if (ec) throw ConfigError(a, 0, 0, "", "cannot read folder: " + ec.message());
      for (const auto& e : it)
        if (e.is_regular_file() && (e.path().extension() == ".yaml" || e.path().extension() == ".yml"))
          files.push_back(e.path());
      std::sort(files.begin(), files.end());
      if (files.empty()) throw ConfigError(a, 0, 0, "", "the folder holds no .yaml scenario");
      out.insert(out.end(), files.begin(), files.end());
    } else {
      out.push_back(p);
    }
  }
  return out;
}

void warn_nan_figures(const Json& summary, const std::string& command) {
  for (const std::string& f : bench::nan_figures(summary))
    std::cerr << "otsimu " << command << ": warning: " << f << " is not a number (no run gave this figure)\n";
}

void add_figures_option(CLI::App& command) {
  command.add_option("--figures", "file format of the figures")
      ->type_name("FORMAT")
      ->check(choices({"png", "pdf", "svg"}))
      ->default_str("png");
}

plot::FigureFormat figures_format(const Args& args) { return plot::parse_figure_format(args.get("figures")); }

}  // namespace otsimu::cli
