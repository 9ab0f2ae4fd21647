// otsimu trocar: the instrument's tip through occlusion with a trocar port constraint (issue 17).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <thread>

#include <fmt/format.h>

#include "bench/cli/cli_common.hpp"
#include "bench/io/json.hpp"
#include "bench/io/output_dir.hpp"
#include "bench/io/recording_io.hpp"
#include "bench/report/trocar_report.hpp"
#include "bench/studies/trocar.hpp"
#include "bench/studies/trocar_clip.hpp"
#include "sim/mis_scene.hpp"
#include "sim/render/clip.hpp"
#include "sim/world.hpp"

namespace otsimu::cli {

void add_trocar(Cli& cmds) {
  CLI::App& c = cmds.add("trocar", "Tip position through occlusion with a trocar port constraint (MIS scene)", run_trocar);
  c.description(
      "Monte Carlo over runs of an analytic hand-held MIS motion about a port: the marker seen for visible_s,\n"
      "then hidden for occluded_s while the surgeon keeps pivoting and inserting. Three estimates of the tip:\n"
      "the position eskf with the port constraint (port from the least squares of the visible shaft lines),\n"
      "the same without it (IMU double integration), and the orientation-only eskf with the depth frozen.\n"
      "Writes summary.json, runs.csv and tip_error.png (--figures) into --out; a table on stdout.\n"
      "With --pivot-recording: a real pivot recording with injected occlusion windows, the tip held at the\n"
      "pivot (the constraint alone, no IMU) against the hidden frames; pivot_replay.json.");
  positionals(c, "SCENARIO", "trocar scenario YAML (scenarios/mis/*.yaml)", 0, 1);
  c.add_option("--runs", "Monte Carlo runs (default: the scenario's `runs`)")->type_name("N")->check(integer(1, 1000000));
  c.add_option("--threads", "worker threads (results are identical for any count)")->type_name("K")->check(integer(1, 256))
      ->default_str(std::to_string(std::max(1u, std::thread::hardware_concurrency())));
  c.add_option("--pivot-recording", "pose lines of a pivot recording (instead of SCENARIO)")->type_name("FILE");
  c.add_option("--visible-s", "pivot replay: visible time before and between windows")->type_name("S")->check(number(0.1))->default_str("4");
  c.add_option("--hidden-s", "pivot replay: length of each occlusion window")->type_name("S")->check(number(0.05))->default_str("2");
  c.add_option("-o,--out", "output folder")->type_name("DIR")->required();
  flag(c, "--quiet", "no progress on stderr");
  flag(c, "--clip", "also render one run in models/mis.xml into DIR/clip.mp4 (PNG frames without ffmpeg): "
                    "the instrument, the hand, the true and estimated tip and port");
  c.add_option("--clip-run", "the run the clip shows")->type_name("K")->check(integer(0))->default_str("0");
  c.add_option("--clip-camera", "the clip's viewpoint")->type_name("VIEW")->check(choices({"side", "top", "ots"}))->default_str("side");
  c.add_option("--clip-from", "start of the clip [s; default: 2 s before the window]")->type_name("S")->check(number(0.0));
  add_figures_option(c);
  c.footer("examples:\n  otsimu trocar scenarios/mis/trocar.yaml --out out/trocar\n"
           "  otsimu trocar scenarios/mis/trocar_hand_tactical.yaml --clip --out out/trocar-hand\n"
           "  otsimu trocar --pivot-recording ../shared/data/pivot-poses/pivot_poses.txt --hidden-s 2 --out out/trocar-pivot");
}

namespace {

// The clip's start: --clip-from, or 2 s before the window; a UsageError when it is not before the
// window's end (checked before the study runs).
double clip_from_s(const Args& args, const bench::TrocarScenario& s) {
  const double end_s = s.visible_s + s.occluded_s;
  const double from_s = args.has("clip-from") ? args.get_double("clip-from") : std::max(0.0, s.visible_s - 2.0);
  if (!(from_s < end_s))
    throw UsageError("otsimu trocar: --clip-from " + args.get("clip-from") + " must lie before the window's end (" +
                     fmt::format("{:g}", end_s) + " s)");
  return from_s;
}

// The clip draws the instrument of models/mis.xml: a scenario with another shaft would show a
// tip error that is not the filter's (checked before the study runs).
void check_clip_model(const bench::TrocarScenario& s) {
  sim::World world = sim::World::load(sim::default_mis_model_path());
  const double model_mm = -sim::Testbed(world).rig_geometry().p_MT_M.z() * 1e3;
  if (std::abs(model_mm - s.scene.shaft_length_mm) > 1e-6)
    throw UsageError(fmt::format("otsimu trocar: --clip draws models/mis.xml's {:g} mm shaft; the scenario's "
                                 "scene.shaft_length_mm is {:g}", model_mm, s.scene.shaft_length_mm));
}

// One run of the study again, its constrained filter's states drawn over the MIS model.
void write_trocar_clip(const Args& args, const bench::TrocarScenario& s, const std::filesystem::path& out) {
  const auto run = static_cast<std::uint64_t>(args.get_int("clip-run"));
  const double end_s = s.visible_s + s.occluded_s;
  const double from_s = clip_from_s(args, s);
  const TruthTrajectory truth = bench::trocar_truth(s);
  std::vector<bench::TrocarState> states;
  (void)bench::run_trocar_once(s, truth, run, &states);
  sim::World world = sim::World::load(sim::default_mis_model_path());
  render::ClipOptions o;
  o.render.camera = render::parse_camera_view(args.get("clip-camera"));
  o.render.filter_name = "eskf_trocar";
  o.render.scene.hand = bench::trocar_hand(s, sim::Testbed(world));
  const std::vector<TimeNs> times = render::clip_frame_times(s_to_ns(from_s), s_to_ns(end_s), o.fps, 1.0, truth.dt_ns);
  const std::vector<render::ClipFrame> frames = bench::trocar_clip_frames(s, truth, states, times);
  Progress progress("clip " + out.filename().string(), static_cast<int>(frames.size()), args.flag("quiet"), "frames");
  render::ClipHooks hooks;
  hooks.progress = [&](std::size_t done, std::size_t) { progress.update(static_cast<int>(done)); };
  hooks.cancel = [] { return interrupted(); };
  try {
    const render::ClipResult r = render::render_clip(world, frames, o, out, hooks);
    progress.finish();
    if (!args.flag("quiet")) std::cerr << r.status << "\n";
  } catch (const render::ClipCancelled&) {
    throw Interrupted{};
  }
}

int run_pivot_replay(const Args& args) {
  const std::string file = args.get("pivot-recording");
  const recording::OtsRecording rec = recording::read_pose_lines(file);
  const bench::PivotReplay r =
      bench::replay_pivot_constraint(rec.samples, args.get_double("visible-s"), args.get_double("hidden-s"), file);
  if (r.hidden_poses == 0) throw UsageError("otsimu trocar: " + file + ": no pose falls in an occlusion window");
  if (interrupted()) throw Interrupted{};
  OutputDir out(args.get("out"));
  write_text_file(out.file("pivot_replay.json"), json_pretty(bench::pivot_replay_json(r)) + "\n");
  out.commit();
  std::cout << bench::pivot_replay_text(r);
  return kExitOk;
}

}  // namespace

int run_trocar(const Args& args) {
  if (args.has("pivot-recording")) {
    if (args.has("SCENARIO")) throw UsageError("otsimu trocar: give SCENARIO or --pivot-recording, not both");
    return run_pivot_replay(args);
  }
  if (!args.has("SCENARIO")) throw UsageError("otsimu trocar: needs SCENARIO (or --pivot-recording FILE)");
  const std::string file = args.get("SCENARIO");
  Json effective = Json::object();
  const bench::TrocarScenario s = bench::load_trocar_scenario(file, &effective);
  if (args.flag("clip")) {
    (void)clip_from_s(args, s);
    check_clip_model(s);
  }
  const int runs = args.has("runs") ? static_cast<int>(args.get_int("runs")) : s.runs;
  const int threads = static_cast<int>(args.get_int("threads"));
  Progress progress("trocar " + file, runs, args.flag("quiet"));
  const bench::TrocarStudy study =
      bench::run_trocar(s, runs, threads, [&](int done, int) { progress.update(done); }, [] { return interrupted(); });
  if (interrupted()) throw Interrupted{};
  progress.finish();
  const Json summary = bench::trocar_summary(study, file, effective);
  const plot::FigureFormat figures = figures_format(args);
  OutputDir out(args.get("out"));
  write_text_file(out.file("summary.json"), json_pretty(summary) + "\n");
  write_text_file(out.file("runs.csv"), bench::trocar_runs_csv(study));
  bench::trocar_plot(study, out.file("tip_error" + plot::figure_extension(figures)), figures);
  if (args.flag("clip")) write_trocar_clip(args, s, out.file("clip.mp4"));
  if (interrupted()) throw Interrupted{};
  out.commit();
  std::cout << bench::trocar_table(summary);
  return kExitOk;
}

}  // namespace otsimu::cli
