// otsimu render: an offscreen clip of one Monte Carlo run, the one `otsimu bench` reports for the
// same scenario, variant and run index.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "bench/cli/cli_common.hpp"
#include "bench/io/output_dir.hpp"
#include "bench/studies/run_clip.hpp"
#include "bench/eval/runner.hpp"
#include "sim/render/clip.hpp"
#include "sim/testbed.hpp"
#include "sim/world.hpp"

namespace otsimu::cli {
namespace {

// "640x480" -> {640, 480}; "" when fine, else what it should be.
std::string size_problem(std::string_view v) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  const std::string s(v);
  if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X'))
    return "expects WIDTHxHEIGHT in pixels, e.g. 640x480";
  if (w <= 0 || h <= 0) return "expects a width and a height above 0";
  return "";
}

std::pair<int, int> parse_size(const std::string& v) {
  int w = 0, h = 0;
  char x = 0;
  std::sscanf(v.c_str(), "%d%c%d", &w, &x, &h);
  return {w, h};
}

}  // namespace

void add_render(Cli& cmds) {
  CLI::App& c = cmds.add("render", "Render an offscreen clip of one run: truth, estimate, lines of sight", run_render);
  c.description("Simulates a scenario variant exactly as `otsimu bench` does for one Monte Carlo run (same seed,\n"
      "same streams, same filter run) and renders it offscreen through OSMesa: the stage, marker,\n"
      "instrument, OTS and hand; the filter's estimate as a translucent ghost instrument; the lines of\n"
      "sight from the OTS lenses to each sphere (green seen, red blocked); and a text panel with the\n"
      "time, OTS state, filter, orientation error and tip error. Writes an MP4 (H.264) through ffmpeg\n"
      "when it is installed, else a folder of PNG frames, and says which on stderr. No display needed.");
  positionals(c, "SCENARIO", "scenario YAML file", 1, 1);
  c.add_option("-o,--out", "clip to write (.mp4), or a folder for PNG frames")->type_name("FILE")->required();
  c.add_option("--variant", "variant index (0-based, in file order)")->type_name("K")->check(integer(0))->default_str("0");
  c.add_option("--run", "Monte Carlo run index (as in runs.csv of otsimu bench)")->type_name("K")->check(integer(0))->default_str("0");
  c.add_option("--filter", "filter whose estimate is shown (default: the scenario's first)")->type_name("NAME");
  c.add_option("--camera", "viewpoint")->type_name("VIEW")->check(choices({"side", "top", "ots"}))->default_str("side");
  c.add_option("--size", "frame size in pixels (even numbers for MP4)")->type_name("WxH")->default_str("640x480")->check(check(size_problem));
  c.add_option("--fps", "video frames per second")->type_name("N")->check(number(0.0, 240.0, true))->default_str("30");
  c.add_option("--speed", "simulated seconds per video second")->type_name("X")->check(number(0.0, 100.0, true))->default_str("1");
  c.add_option("--from", "start of the clip [s of simulated time; default: the start of the run]")->type_name("S")->check(number(0.0));
  c.add_option("--to", "end of the clip [s; default: the end of the run]")->type_name("S")->check(number(0.0));
  c.add_option("--format", "auto: MP4 if ffmpeg is found, else PNG frames")->type_name("F")->check(choices({"auto", "mp4", "png"}))->default_str("auto");
  c.add_option("--quality", "fast (no shadows or reflections) or full")->type_name("Q")->check(choices({"fast", "full"}))->default_str("fast");
  c.add_option("--ghost-gain", "draw the ghost's orientation error magnified G times (>= 1)")->type_name("G")->check(number(1.0))->default_str("1");
  c.add_option("--ffmpeg", "the encoder (a name on PATH or a path)")->type_name("PATH")->default_str("ffmpeg");
  flag(c, "--quiet", "no progress on stderr");
}

int run_render(const Args& args) {
  const bench::Scenario s = selected_variant(args, "render");
  if (s.experiment != bench::Experiment::kTracking)
    throw UsageError("otsimu render: " + s.file.string() + " is a calibration experiment; render a tracking scenario");
  std::size_t filter_index = 0;
  if (args.has("filter")) {
    const std::string name = args.get("filter");
    std::string known;
    bool found = false;
    for (std::size_t i = 0; i < s.filters.size(); ++i) {
      known += (i ? ", " : "") + s.filters[i].name;
      if (s.filters[i].name == name && !found) {
        filter_index = i;
        found = true;
      }
    }
    if (!found) throw UsageError("otsimu render: --filter " + name + " is not in the scenario's filters (" + known + ")");
  }
  const double duration_s = s.duration_s();
  const double from_s = args.has("from") ? args.get_double("from") : 0.0;
  const double to_s = args.has("to") ? args.get_double("to") : duration_s;
  if (!(from_s < to_s) || to_s > duration_s + 1e-9) {
    std::ostringstream m;
    m << "otsimu render: --from " << from_s << " --to " << to_s << " must satisfy 0 <= from < to <= " << duration_s
      << " s (the run's length)";
    throw UsageError(m.str());
  }

  render::ClipOptions o;
  o.render.camera = render::parse_camera_view(args.get("camera"));
  std::tie(o.render.width, o.render.height) = parse_size(args.get("size"));
  o.render.quality = render::parse_render_quality(args.get("quality"));
  o.render.ghost_error_gain = args.get_double("ghost-gain");
  o.render.filter_name = s.filters[filter_index].name;
  o.fps = args.get_double("fps");
  o.format = render::parse_clip_format(args.get("format"));
  o.ffmpeg = args.get("ffmpeg");
  o.validate();  // before the simulation: a bad size is reported at once
  const std::filesystem::path out = args.get("out");
  if (o.format != render::ClipFormat::kPng && out.has_extension() && out.extension() != ".mp4")
    throw UsageError("otsimu render: --out " + out.string() + ": an MP4 clip needs the .mp4 extension");
  if (o.format == render::ClipFormat::kMp4 && !render::find_program(o.ffmpeg))
    throw UsageError("otsimu render: --format mp4: ffmpeg '" + o.ffmpeg +
                     "' not found; install Debian's ffmpeg package, give --ffmpeg PATH, or use --format png");
  // Before the simulation, so that a typo costs nothing (render_clip checks writability again).
  const std::filesystem::path parent = std::filesystem::absolute(out).parent_path();
  if (!std::filesystem::is_directory(parent))
    throw UsageError("otsimu render: --out " + out.string() + ": folder '" + parent.string() + "' does not exist");

  const bool quiet = args.flag("quiet");
  if (!quiet) std::cerr << "otsimu render: simulating " << s.name << " [" << s.label << "] run " << args.get("run") << "\n";
  const bench::VariantSetup setup = bench::prepare_variant(s);
  o.render.scene = render::SceneSchedule::from(setup.tracking_options);
  const auto run = static_cast<std::uint64_t>(args.get_int("run"));
  // The recorded truth ends on its grid at or before the run's length.
  const TimeNs truth_end_ns = setup.tracking.dt_ns * static_cast<TimeNs>(setup.tracking.samples.size() - 1);
  const std::vector<TimeNs> times =
      render::clip_frame_times(s_to_ns(from_s), std::min(s_to_ns(to_s), truth_end_ns), o.fps,
                               args.get_double("speed"), setup.tracking.dt_ns);
  const bench::RunClip clip = bench::clip_of_run(s, setup, run, filter_index, times);
  if (interrupted()) throw Interrupted{};

  const sim::World world = sim::World::load(sim::default_testbed_model_path());
  Progress progress("render " + out.filename().string(), static_cast<int>(clip.frames.size()), quiet, "frames");
  render::ClipHooks hooks;
  hooks.progress = [&](std::size_t done, std::size_t) { progress.update(static_cast<int>(done)); };
  hooks.cancel = [] { return interrupted(); };
  render::ClipResult r;
  try {
    r = render::render_clip(world, clip.frames, o, out, hooks);
  } catch (const render::ClipCancelled&) {
    throw Interrupted{};
  }
  progress.finish();
  std::cerr << r.status << "\n";

  const bench::FilterRunMetrics& m = clip.metrics.filters[filter_index];
  std::printf("%s [%s] run %llu, filter %s: divergence rate %.4f deg/s, tip error %.3f mm at the window's end, "
              "%zu frames in %.1f s (%.1f frames/s)\n",
              s.name.c_str(), s.label.c_str(), static_cast<unsigned long long>(run), o.render.filter_name.c_str(),
              m.divergence_rate_deg_s, m.tip_error_mm, r.frames, r.wall_seconds,
              r.wall_seconds > 0 ? static_cast<double>(r.frames) / r.wall_seconds : 0.0);
  return kExitOk;
}

}  // namespace otsimu::cli
