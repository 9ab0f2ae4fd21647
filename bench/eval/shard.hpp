#pragma once
// Shards of a Monte Carlo job and their partial results, for sweeps that outgrow one machine.
//
// A job is the tracking variants of some scenario files (flattened in file order, then variant
// order) with a number of runs each: the (variant, run) pairs. `--shard I/N` (0 <= I < N) takes a
// deterministic, contiguous share of those pairs in that order, cut where the cumulative
// estimated cost (simulated seconds per run: the tracking run, plus the calibration sequence when
// it is estimated per run) crosses I/N of the total, so shards carry about equal work and each
// touches few variants (each variant's physics is recorded once per shard that touches it).
//
// A part file holds one shard's per-run metrics and traces (bit for bit, binary), each touched
// variant's deterministic set-up figures, and a header naming the program (version and a hash of
// its executable), the job (scenario files as given, grid, runs) and a fingerprint of every
// variant's effective settings and seed, so `otsimu merge` can refuse a missing, duplicate or
// foreign part. Parts are read back by the same build only (the payload layout is that build's).
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "bench/io/json.hpp"
#include "bench/report/report.hpp"
#include "bench/scenario/scenario.hpp"

namespace otsimu::bench {

struct ShardSpec {
  int index = 0;  // 0-based
  int count = 1;
};
// "I/N" with 0 <= I < N; std::invalid_argument otherwise.
ShardSpec parse_shard(std::string_view text);

// Estimated cost of one run of a variant (simulated seconds), the weight of the split.
double run_cost(const Scenario& s);

// For each variant (with runs[v] runs), the half-open run range [first, end) shard `shard` takes.
struct RunRange {
  std::int64_t first = 0, end = 0;
  bool empty() const { return end <= first; }
};
std::vector<RunRange> shard_ranges(const std::vector<const Scenario*>& variants, const std::vector<int>& runs,
                                   ShardSpec shard);

// "otsimu 0.1.0 (executable <hash>)": what a part must share with the program merging it.
std::string program_identity();

// A hash of every variant's effective settings, label, seed and run count (hex).
std::string job_fingerprint(const std::vector<const Scenario*>& variants, const std::vector<int>& runs);

// One variant's share in a part.
struct PartVariant {
  std::size_t variant = 0;  // flat index into the job's variants
  TrackingVariantResult result;  // scenario is not stored (the merge reloads it); mc.runs/traces by run
};

struct Part {
  std::filesystem::path path;
  Json header;
  std::vector<PartVariant> variants;
};

// Writes `header` (which write_part completes with the variants' set-up figures) and the
// results. The results' mc.runs[k].run are their run indexes.
void write_part(const std::filesystem::path& file, Json header, const std::vector<PartVariant>& variants);
// Reads a part file (or DIR/part.otsimu); std::invalid_argument naming the file when it is not one.
Part read_part(const std::filesystem::path& path);

inline constexpr const char* kPartFileName = "part.otsimu";

}  // namespace otsimu::bench
