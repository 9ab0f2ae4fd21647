#include "sim/render/clip.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <future>
#include <optional>
#include <stdexcept>
#include <system_error>

#include "sim/render/image.hpp"

namespace otsimu::render {
namespace fs = std::filesystem;
namespace {

// Built by appending: GCC 12 misreports "literal" + std::string here (-Wrestrict, PR 105651).
std::string quoted(const fs::path& p) {
  std::string q(1, '\'');
  q.append(p.string());
  q.push_back('\'');
  return q;
}

std::string hidden_name(const fs::path& name, const std::string& tail) {
  std::string h(1, '.');
  h.append(name.string());
  h.append(tail);
  return h;
}

std::string fmt_fps(double fps) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", fps);
  return buf;
}

std::string unique_suffix() {
  static std::atomic<unsigned> counter{0};
  return ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
}

// The folder `out` goes into; it must exist (we create no folders that could be left behind).
fs::path existing_parent(const fs::path& out) {
  fs::path parent = out.parent_path();
  if (parent.empty()) parent = ".";
  std::error_code ec;
  const fs::file_status st = fs::status(parent, ec);
  if (!fs::exists(st)) throw RenderError("cannot write clip " + quoted(out) + ": folder " + quoted(parent) + " does not exist");
  if (!fs::is_directory(st)) throw RenderError("cannot write clip " + quoted(out) + ": " + quoted(parent) + " is not a folder");
  return parent;
}

// What ffmpeg left, checked before it replaces anything: on disk (fsync reports a write the
// kernel could not complete, e.g. a full file system) and a whole MP4, its top-level boxes
// adding up to the file's size with ftyp, moov and mdat among them. ffmpeg can exit 0 with a
// truncated file; this is what makes "wrote clip.mp4" true.
void check_complete_mp4(const fs::path& file, const fs::path& target) {
  const auto fail = [&](const std::string& why) {
    throw RenderError("cannot write clip " + quoted(target) + ": ffmpeg exited 0 but " + why +
                      " (file system full?); the previous file, if any, is left as it was");
  };
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail("its output cannot be opened: " + std::string(std::strerror(errno)));
  if (::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    fail("its output could not be written to disk: " + std::string(std::strerror(e)));
  }
  const off_t size = ::lseek(fd, 0, SEEK_END);
  bool ftyp = false, moov = false, mdat = false;
  off_t at = 0;
  std::string problem;
  while (at < size) {
    unsigned char h[16];
    if (size - at < 8 || ::pread(fd, h, 8, at) != 8) {
      problem = "a box header is cut at byte " + std::to_string(at);
      break;
    }
    std::uint64_t box = (std::uint64_t{h[0]} << 24) | (std::uint64_t{h[1]} << 16) | (std::uint64_t{h[2]} << 8) | h[3];
    const std::string type(reinterpret_cast<const char*>(h + 4), 4);
    if (box == 1) {
      if (size - at < 16 || ::pread(fd, h + 8, 8, at + 8) != 8) {
        problem = "a box header is cut at byte " + std::to_string(at);
        break;
      }
      box = 0;
      for (int i = 8; i < 16; ++i) box = (box << 8) | h[i];
    } else if (box == 0) {
      box = static_cast<std::uint64_t>(size - at);
    }
    if (box < 8 || box > static_cast<std::uint64_t>(size - at)) {
      problem = "box '" + type + "' at byte " + std::to_string(at) + " runs past the end of the file";
      break;
    }
    ftyp = ftyp || (type == "ftyp" && at == 0);
    moov = moov || type == "moov";
    mdat = mdat || type == "mdat";
    at += static_cast<off_t>(box);
  }
  ::close(fd);
  if (!problem.empty()) fail("its output is truncated: " + problem);
  if (!ftyp || !moov || !mdat)
    fail("its output of " + std::to_string(size) + " bytes is not a whole MP4 (no " +
         std::string(!ftyp ? "ftyp" : !moov ? "moov" : "mdat") + " box)");
}

// A hidden temporary file beside the target, renamed over it on commit, removed otherwise.
class TempFile {
 public:
  explicit TempFile(const fs::path& target) : target_(target) {
    const fs::path parent = existing_parent(target);
    std::error_code ec;
    if (fs::is_directory(target, ec)) throw RenderError("cannot write clip " + quoted(target) + ": it is a folder");
    if (target.filename().empty()) throw RenderError("cannot write clip " + quoted(target) + ": no file name");
    temp_ = parent / hidden_name(target.filename(), unique_suffix() + target.extension().string());
    const int fd = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) {
      throw RenderError("cannot write clip " + quoted(target) + ": creating " + quoted(temp_) + ": " +
                        std::strerror(errno));
    }
    ::close(fd);
  }
  ~TempFile() {
    if (!committed_) {
      std::error_code ec;
      fs::remove(temp_, ec);
    }
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;

  const fs::path& path() const { return temp_; }
  void commit() {
    std::error_code ec;
    fs::rename(temp_, target_, ec);
    if (ec) throw RenderError("cannot write clip " + quoted(target_) + ": renaming " + quoted(temp_) + ": " + ec.message());
    committed_ = true;
  }

 private:
  fs::path target_, temp_;
  bool committed_ = false;
};

bool is_frame_file(const fs::path& p) {
  const std::string name = p.filename().string();
  return name.rfind("frame_", 0) == 0 && p.extension() == ".png";
}

// A hidden staging folder beside the target folder. On commit it becomes the target, or, when the
// target exists, replaces the target's frame_*.png files (others are left alone).
class StagingFolder {
 public:
  explicit StagingFolder(const fs::path& target) : target_(target) {
    const fs::path parent = existing_parent(target);
    std::error_code ec;
    const fs::file_status st = fs::status(target, ec);
    if (fs::exists(st) && !fs::is_directory(st)) {
      throw RenderError("cannot write PNG frames to " + quoted(target) + ": it exists and is not a folder");
    }
    if (fs::exists(st) && ::access(target.c_str(), W_OK) != 0) {
      throw RenderError("cannot write PNG frames to " + quoted(target) + ": " + std::strerror(errno));
    }
    fs::path name = target.filename();
    if (name.empty()) name = target.parent_path().filename();
    staging_ = parent / hidden_name(name, unique_suffix());
    if (!fs::create_directory(staging_, ec) || ec) {
      throw RenderError("cannot write PNG frames to " + quoted(target) + ": creating " + quoted(staging_) + ": " +
                        (ec ? ec.message() : std::string("it exists")));
    }
  }
  ~StagingFolder() {
    if (!committed_) {
      std::error_code ec;
      fs::remove_all(staging_, ec);
    }
  }
  StagingFolder(const StagingFolder&) = delete;
  StagingFolder& operator=(const StagingFolder&) = delete;

  const fs::path& path() const { return staging_; }
  void commit() {
    std::error_code ec;
    if (!fs::exists(target_, ec)) {
      fs::rename(staging_, target_, ec);
      if (ec) fail("renaming " + quoted(staging_), ec);
      committed_ = true;
      return;
    }
    // Stale frames of a longer earlier clip would play on after this one.
    for (const fs::directory_entry& e : fs::directory_iterator(target_, ec)) {
      if (e.is_regular_file() && is_frame_file(e.path())) fs::remove(e.path(), ec);
    }
    for (const fs::directory_entry& e : fs::directory_iterator(staging_, ec)) {
      fs::rename(e.path(), target_ / e.path().filename(), ec);
      if (ec) fail("moving " + quoted(e.path()), ec);
    }
    fs::remove_all(staging_, ec);
    committed_ = true;
  }

 private:
  [[noreturn]] void fail(const std::string& what, const std::error_code& ec) const {
    throw RenderError("cannot write PNG frames to " + quoted(target_) + ": " + what + ": " + ec.message());
  }
  fs::path target_, staging_;
  bool committed_ = false;
};

// frame_00000.png ...: five digits, more when the clip needs them, so names sort in order.
std::string frame_name(std::size_t k, std::size_t count) {
  const std::size_t digits = std::max<std::size_t>(5, std::to_string(count > 0 ? count - 1 : 0).size());
  std::string number = std::to_string(k);
  if (number.size() < digits) number.insert(0, digits - number.size(), '0');
  std::string name("frame_");
  name.append(number);
  name.append(".png");
  return name;
}

template <typename Write>
void render_frames(const sim::World& world, const std::vector<ClipFrame>& frames, const ClipOptions& options,
                   const ClipHooks& hooks, Write&& write) {
  SceneRenderer renderer(world, options.render);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (hooks.cancel && hooks.cancel()) {
      throw ClipCancelled("clip cancelled after " + std::to_string(k) + " of " + std::to_string(frames.size()) +
                          " frames; nothing written");
    }
    write(k, renderer.render(frames[k]));
    if (hooks.progress) hooks.progress(k + 1, frames.size());
  }
}

}  // namespace

std::string_view to_string(ClipFormat format) {
  switch (format) {
    case ClipFormat::kAuto: return "auto";
    case ClipFormat::kMp4: return "mp4";
    case ClipFormat::kPng: return "png";
  }
  return "?";
}

ClipFormat parse_clip_format(std::string_view name) {
  for (const ClipFormat f : {ClipFormat::kAuto, ClipFormat::kMp4, ClipFormat::kPng}) {
    if (name == to_string(f)) return f;
  }
  throw std::invalid_argument("clip format '" + std::string(name) + "' is not one of: auto, mp4, png");
}

void ClipOptions::validate() const {
  render.validate();
  if (!std::isfinite(fps) || fps <= 0.0 || fps > 1000.0) {
    throw std::invalid_argument("ClipOptions: fps must be in (0, 1000]; got " + fmt_fps(fps));
  }
  if (format != ClipFormat::kPng) {
    Mp4EncoderOptions mp4;
    mp4.width = render.width;
    mp4.height = render.height;
    mp4.fps = fps;
    mp4.x264_preset = x264_preset;
    mp4.crf = crf;
    mp4.validate();
  }
}

fs::path png_folder_for(const fs::path& out, ClipFormat requested) {
  if (requested == ClipFormat::kPng || !out.has_extension()) return out;
  fs::path folder = out;
  folder.replace_extension();
  folder += "_frames";
  return folder;
}

ClipResult render_clip(const sim::World& world, const std::vector<ClipFrame>& frames, const ClipOptions& options,
                       const fs::path& out, const ClipHooks& hooks) {
  options.validate();
  if (frames.empty()) throw std::invalid_argument("render_clip: no frames to render for " + quoted(out));
  if (out.empty()) throw std::invalid_argument("render_clip: empty output path");

  const auto t0 = std::chrono::steady_clock::now();
  ClipResult result;
  result.frames = frames.size();
  result.width = options.render.width;
  result.height = options.render.height;
  result.fps = options.fps;
  const std::string geometry = std::to_string(frames.size()) + " frames, " + std::to_string(result.width) + " x " +
                               std::to_string(result.height) + " px, " + fmt_fps(options.fps) + " fps";

  std::optional<fs::path> ffmpeg;
  std::string fallback_reason;
  if (options.format != ClipFormat::kPng) {
    ffmpeg = find_program(options.ffmpeg);
    if (!ffmpeg) {
      const char* path_env = std::getenv("PATH");
      const std::string where = options.ffmpeg.find('/') != std::string::npos
                                    ? std::string("(no executable file there)")
                                    : std::string("on PATH=") + (path_env ? path_env : "(unset)");
      fallback_reason = "ffmpeg '" + options.ffmpeg + "' not found " + where;
      if (options.format == ClipFormat::kMp4) {
        throw RenderError("cannot write MP4 " + quoted(out) + ": " + fallback_reason +
                          "; install Debian's ffmpeg package, name the program (ffmpeg option), or ask for PNG frames");
      }
    }
  }

  if (ffmpeg) {
    TempFile file(out);
    Mp4EncoderOptions mp4;
    mp4.width = options.render.width;
    mp4.height = options.render.height;
    mp4.fps = options.fps;
    mp4.x264_preset = options.x264_preset;
    mp4.crf = options.crf;
    FfmpegMp4Writer encoder(*ffmpeg, file.path(), mp4);
    render_frames(world, frames, options, hooks, [&](std::size_t, const RgbImage& image) { encoder.write(image); });
    encoder.finish();
    check_complete_mp4(file.path(), out);
    file.commit();
    result.format = ClipFormat::kMp4;
    result.path = out;
    result.encoder = *ffmpeg;
    result.status = "wrote " + out.string() + ": " + geometry + ", H.264 yuv420p (" + ffmpeg->string() + ")";
  } else {
    const fs::path folder = png_folder_for(out, options.format);
    StagingFolder staging(folder);
    // Frame k is compressed on a second thread while frame k + 1 renders (PNG's deflate costs
    // about as much as a fast frame). One write in flight: wait for it before reusing the buffer.
    // `buffer` outlives `pending`, whose destructor waits for the write if rendering throws.
    RgbImage buffer;
    std::future<void> pending;
    render_frames(world, frames, options, hooks, [&](std::size_t k, const RgbImage& image) {
      if (pending.valid()) pending.get();
      buffer = image;
      pending = std::async(std::launch::async, [&buffer, path = staging.path() / frame_name(k, frames.size())] {
        write_png(buffer, path);
      });
    });
    if (pending.valid()) pending.get();
    staging.commit();
    result.format = ClipFormat::kPng;
    result.path = folder;
    result.status = "wrote " + std::to_string(frames.size()) + " PNG frames (" + std::to_string(result.width) + " x " +
                    std::to_string(result.height) + " px, " + fmt_fps(options.fps) + " fps) to " +
                    folder.string() + "/";
    if (!fallback_reason.empty()) result.status = fallback_reason + ": " + result.status + " instead of " + out.string();
  }
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

std::vector<TimeNs> clip_frame_times(TimeNs start_ns, TimeNs end_ns, double fps, double speed, TimeNs grid_ns) {
  if (end_ns < start_ns || !std::isfinite(fps) || fps <= 0.0 || !std::isfinite(speed) || speed <= 0.0 || grid_ns <= 0) {
    throw std::invalid_argument("clip_frame_times: need start <= end, fps and speed positive and finite, grid > 0; "
                                "got start " + std::to_string(start_ns) + " ns, end " + std::to_string(end_ns) +
                                " ns, fps " + fmt_fps(fps) + ", speed " + fmt_fps(speed) + ", grid " +
                                std::to_string(grid_ns) + " ns");
  }
  const double step_ns = speed / fps * 1e9;
  std::vector<TimeNs> times;
  for (std::int64_t k = 0;; ++k) {
    const double offset_ns = static_cast<double>(k) * step_ns;
    const TimeNs t = start_ns + static_cast<TimeNs>(std::llround(offset_ns / static_cast<double>(grid_ns))) * grid_ns;
    if (t > end_ns) break;
    times.push_back(t);
  }
  return times;
}

}  // namespace otsimu::render
