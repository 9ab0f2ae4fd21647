// otsimu merge: the parts of `bench --shard` / `sweep --shard` into what one process writes.
#include <algorithm>
#include <iostream>
#include <map>

#include "bench/cli/cli_common.hpp"
#include "bench/cli/sweep_job.hpp"

namespace otsimu::cli {
namespace {

std::string shard_name(const bench::Part& p) {
  const Json& s = p.header.at("shard");
  return std::to_string(s.at("index").get<std::int64_t>()) + "/" + std::to_string(s.at("count").get<std::int64_t>());
}

std::vector<std::string> strings(const Json& a) {
  std::vector<std::string> v;
  for (const Json& e : a) v.push_back(e.get<std::string>());
  return v;
}

// Why part `b` does not belong with part `a` ("" if it does).
std::string foreign(const bench::Part& a, const bench::Part& b) {
  const Json& ha = a.header;
  const Json& hb = b.header;
  if (!(ha.at("program") == hb.at("program")))
    return "was written by a different program (" + hb.at("program").get<std::string>() + ", not " +
           ha.at("program").get<std::string>() + ")";
  if (!(ha.at("command") == hb.at("command")) || !(ha.at("grid") == hb.at("grid")) ||
      !(ha.at("labels") == hb.at("labels")))
    return "is from a different scenario or grid (" + hb.at("command").get<std::string>() + " of " + json_compact(hb.at("files")) +
           ", grid " + json_compact(hb.at("grid")) + ")";
  if (!(ha.at("seeds") == hb.at("seeds"))) return "was run with a different seed (" + json_compact(hb.at("seeds")) + ")";
  if (!(ha.at("files") == hb.at("files")))
    return "is from different scenario files (" + json_compact(hb.at("files")) + ")";
  if (!(ha.at("runs_override") == hb.at("runs_override")) || !(ha.at("fingerprint") == hb.at("fingerprint")))
    return "is from different scenario settings or run counts (fingerprint " + hb.at("fingerprint").get<std::string>() + ")";
  if (!(ha.at("shard").at("count") == hb.at("shard").at("count")))
    return "is shard " + shard_name(b) + ", of a different split than " + shard_name(a);
  return "";
}

}  // namespace

void add_merge(Cli& cmds) {
  CLI::App& c = cmds.add("merge", "Combine the parts of `bench --shard` / `sweep --shard` into one result", run_merge);
  c.description("Reads the parts (part.otsimu files, or the --out folders of the shards), checks that they are\n"
      "exactly the shards 0..N-1 of one job (same program, scenarios, grid, seeds and runs), and writes\n"
      "the summary.json, runs.csv and plots/ that one process would have written: the same numbers\n"
      "for any N and any order of the parts (timing fields aside). The scenario files are read again\n"
      "(from the absolute paths the parts recorded) and must not have changed.");
  positionals(c, "PART", "part files or shard output folders", 1, kMany);
  c.add_option("-o,--out", "output folder")->type_name("DIR")->required();
  flag(c, "--no-plots", "skip the figures");
  add_figures_option(c);
  flag(c, "--consistency", "also the NEES/NIS plots of `otsimu bench --consistency`");
  flag(c, "--quiet", "no summary line on stderr");
  c.footer("example:\n  otsimu merge out/part0 out/part1 out/part2 out/part3 --out out/sweep");
}

int run_merge(const Args& args) {
  std::vector<bench::Part> parts;
  for (const std::string& p : args.get_all("PART")) parts.push_back(bench::read_part(p));
  const bench::Part& first = parts.front();
  const std::string me = bench::program_identity();
  if (first.header.at("program").get<std::string>() != me)
    throw std::invalid_argument(first.path.string() + ": written by " + first.header.at("program").get<std::string>() +
                                ", and this is " + me + "; merge with the program that computed the parts");
  for (const bench::Part& p : parts) {
    const std::string why = foreign(first, p);
    if (!why.empty())
      throw std::invalid_argument("foreign part: " + p.path.string() + " " + why + " (compared with " +
                                  first.path.string() + ")");
  }
  const int count = static_cast<int>(first.header.at("shard").at("count").get<std::int64_t>());
  std::map<int, const bench::Part*> by_index;
  for (const bench::Part& p : parts) {
    const int i = static_cast<int>(p.header.at("shard").at("index").get<std::int64_t>());
    auto [it, fresh] = by_index.emplace(i, &p);
    if (!fresh)
      throw std::invalid_argument("duplicate part: " + it->second->path.string() + " and " + p.path.string() +
                                  " are both shard " + shard_name(p));
  }
  std::string missing;
  for (int i = 0; i < count; ++i)
    if (!by_index.count(i)) missing += (missing.empty() ? "" : ", ") + std::to_string(i) + "/" + std::to_string(count);
  if (!missing.empty()) throw std::invalid_argument("missing part(s): shard " + missing + " of " + std::to_string(count));

  // Reload the job from the recorded files; the settings must still be those the parts ran.
  Job job = load_job(first.header.at("command").get<std::string>(), strings(first.header.at("files")),
                     [&] {
                       std::vector<bench::GridArg> grid;
                       for (const Json& g : first.header.at("grid"))
                         grid.push_back({g.at("key").get<std::string>(), strings(g.at("values"))});
                       return grid;
                     }(),
                     static_cast<int>(first.header.at("runs_override").get<std::int64_t>()),
                     strings(first.header.at("files_absolute")));
  if (bench::job_fingerprint(job.flat, job.runs) != first.header.at("fingerprint").get<std::string>())
    throw std::invalid_argument("the scenario files " + json_compact(first.header.at("files")) +
                                " changed since the parts were computed (their settings no longer match)");

  // Every (variant, run) exactly once, in shard order (contiguous), then by run.
  std::vector<bench::TrackingVariantResult> results(job.flat.size());
  std::vector<char> seen(job.flat.size(), 0);
  for (const auto& [index, part] : by_index) {
    for (const bench::PartVariant& pv : part->variants) {
      if (pv.variant >= job.flat.size())
        throw std::invalid_argument(part->path.string() + ": variant " + std::to_string(pv.variant) + " is not in the job");
      bench::TrackingVariantResult& r = results[pv.variant];
      const bench::TrackingVariantResult& q = pv.result;
      if (!seen[pv.variant]) {
        r.floor_deg_s = q.floor_deg_s;
        r.physics_s = q.physics_s;
        r.ots_cov_theta_O = q.ots_cov_theta_O;
        r.stage_axis_O = q.stage_axis_O;
        seen[pv.variant] = 1;
      } else {
        r.physics_s = std::max(r.physics_s, q.physics_s);
      }
      r.mc.wall_s += q.mc.wall_s;
      for (std::size_t k = 0; k < q.mc.runs.size(); ++k) {
        if (q.mc.runs[k].run != r.mc.runs.size())
          throw std::invalid_argument(part->path.string() + ": " + job.flat[pv.variant]->label + " run " +
                                      std::to_string(q.mc.runs[k].run) + " out of place (expected run " +
                                      std::to_string(r.mc.runs.size()) + ")");
        r.mc.runs.push_back(q.mc.runs[k]);
        r.mc.traces.push_back(q.mc.traces[k]);
      }
    }
  }
  for (std::size_t v = 0; v < job.flat.size(); ++v)
    if (results[v].mc.runs.size() != static_cast<std::size_t>(job.runs[v]))
      throw std::invalid_argument("the parts hold " + std::to_string(results[v].mc.runs.size()) + " of the " +
                                  std::to_string(job.runs[v]) + " runs of " + job.flat[v]->name + " / " +
                                  job.flat[v]->label);
  OutputOptions o;
  o.plots = !args.flag("no-plots");
  o.figures = figures_format(args);
  o.consistency = args.flag("consistency");
  o.quiet = args.flag("quiet");
  o.threads = static_cast<int>(first.header.at("threads").get<std::int64_t>());
  write_job_outputs(job, std::move(results), args.get("out"), o);
  return kExitOk;
}

}  // namespace otsimu::cli
