#pragma once
// What `otsimu sweep`, `otsimu bench --shard` and `otsimu merge` share (cmd_sweep.cpp): a job of
// tracking variants, the share of one shard, and the outputs one process writes for a whole job.
#include <filesystem>
#include <string>
#include <vector>

#include "bench/cli/cli_app.hpp"
#include "bench/io/json.hpp"
#include "bench/report/report.hpp"
#include "bench/scenario/scenario.hpp"
#include "bench/eval/shard.hpp"

namespace otsimu::cli {

struct Job {
  std::string command;                 // "bench" or "sweep": the summary's, and the sweep reports
  std::vector<std::string> files;      // as given (the summary's "file")
  std::vector<bench::GridArg> grid;
  int runs_override = 0;               // 0: each scenario's `runs`
  std::vector<std::vector<bench::Scenario>> groups;  // per file, its variants
  std::vector<const bench::Scenario*> flat;          // every variant, file order then variant order
  std::vector<int> runs;                             // per flat variant
  std::vector<std::size_t> group_of;                 // per flat variant
};

// Loads and validates every scenario (with the grid); a UsageError for a calibration experiment.
// `load_from` (same length as files, optional) are the paths to read instead (the merge reads the
// absolute paths the parts recorded).
Job load_job(std::string command, const std::vector<std::string>& files, std::vector<bench::GridArg> grid,
             int runs_override, const std::vector<std::string>& load_from = {});

// The part header: program, job, fingerprint, shard.
Json job_header(const Job& job, bench::ShardSpec shard, int threads);

// Runs the shard's share of the job's (variant, run) pairs.
std::vector<bench::PartVariant> compute_shard(const Job& job, bench::ShardSpec shard, int threads, bool quiet);

struct OutputOptions {
  bool plots = true;
  bool consistency = false;
  plot::FigureFormat figures = plot::FigureFormat::kPng;
  bool quiet = false;
  int threads = 1;
};
// summary.json, runs.csv and plots/ of the whole job (results per flat variant, all runs, by run),
// the tables on stdout: what `otsimu bench` writes, plus the sweep reports for a sweep.
void write_job_outputs(const Job& job, std::vector<bench::TrackingVariantResult> results,
                       const std::filesystem::path& out_dir, const OutputOptions& options);

// `otsimu bench --shard I/N`.
int run_bench_shard(const Args& args);

int run_sweep(const Args& args);
int run_merge(const Args& args);
void add_sweep(Cli& cmds);
void add_merge(Cli& cmds);

}  // namespace otsimu::cli
