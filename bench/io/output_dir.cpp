#include "bench/io/output_dir.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace otsimu {

namespace fs = std::filesystem;

namespace {

std::atomic<int> g_signal{0};
std::atomic<bool> g_handlers_installed{false};
std::atomic<unsigned> g_unique{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal flag must be lock-free");

void on_signal(int signal_number) { g_signal.store(signal_number); }

// Signals the caller had ignored stay ignored (`nohup otsimu ...` must survive the terminal).
bool was_ignored(int signal_number) {
  struct sigaction old {};
  return sigaction(signal_number, nullptr, &old) == 0 && old.sa_handler == SIG_IGN;
}
bool g_hup_ignored = false;
bool g_pipe_ignored = false;

void install_handlers_now() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  // One-shot: after the first signal the default action is back, so a second Ctrl-C terminates.
  sa.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  // The terminal closed: stop as for Ctrl-C, unless SIGHUP was ignored when we started (nohup).
  if (!g_hup_ignored) sigaction(SIGHUP, &sa, nullptr);
  // A closed stdout (`otsimu bench ... | head -c 10`): stop as for Ctrl-C, and keep the handler
  // (no SA_RESETHAND) so that the writes still to come fail with EPIPE instead of killing the
  // process before the staging folder is removed.
  struct sigaction pipe {};
  pipe.sa_handler = on_signal;
  sigemptyset(&pipe.sa_mask);
  if (!g_pipe_ignored) sigaction(SIGPIPE, &pipe, nullptr);
}

// Staging folders of earlier runs killed outright (SIGKILL, power loss) for the same --out:
// ".<name>.staging-<pid>-<n>" whose process is gone. Removed before staging anew.
void remove_stale_staging(const fs::path& base, const std::string& name) {
  const std::string prefix = "." + name + ".staging-";
  std::error_code ec;
  for (auto it = fs::directory_iterator(base, ec); !ec && it != fs::directory_iterator(); it.increment(ec)) {
    const std::string f = it->path().filename().string();
    if (f.rfind(prefix, 0) != 0) continue;
    const std::string rest = f.substr(prefix.size());
    const std::size_t dash = rest.find('-');
    if (dash == 0 || dash == std::string::npos) continue;
    if (!std::all_of(rest.begin(), rest.begin() + static_cast<std::ptrdiff_t>(dash), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    const long pid = std::strtol(rest.substr(0, dash).c_str(), nullptr, 10);
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive, or not ours to judge
    std::error_code ignore;
    if (it->is_directory(ignore)) fs::remove_all(it->path(), ignore);
  }
}

// A hidden name unique to this process and call, for staging folders and temporary files:
// ".<name><tag><pid>-<n><extension>".
std::string hidden_name(const std::string& name, const char* tag,
                        const std::string& extension = "") {
  std::string out = ".";
  out += name;
  out += tag;
  out += std::to_string(::getpid());
  out += '-';
  out += std::to_string(g_unique.fetch_add(1));
  out += extension;
  return out;
}

fs::path normalised_absolute(const fs::path& p) {
  if (p.empty()) throw OutputPathError("output path is empty");
  fs::path a = fs::absolute(p).lexically_normal();
  if (a.filename().empty()) a = a.parent_path();  // "out/" -> "out"
  return a;
}

fs::path nearest_existing_ancestor(const fs::path& p) {
  fs::path a = p.parent_path();
  std::error_code ec;
  while (!a.empty() && !fs::exists(a, ec) && a != a.root_path()) a = a.parent_path();
  return a;
}

std::string errno_text(int e) { return std::strerror(e); }

void check_writable_folder(const fs::path& dir, const fs::path& for_output) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw OutputPathError("cannot write '" + for_output.string() + "': '" + dir.string() +
                      "' is not a folder");
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    throw OutputPathError("cannot write '" + for_output.string() + "': '" + dir.string() +
                      "': " + errno_text(errno));
  }
}

// Moves a file into place, replacing an existing one. A rename is atomic; across file systems
// (a mount point inside --out) fall back to copy into a temporary next to the target + rename.
void move_file(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::rename(from, to, ec);
  if (!ec) return;
  if (ec == std::errc::cross_device_link) {
    const fs::path tmp = to.parent_path() / hidden_name(to.filename().string(), ".tmp-");
    fs::copy_file(from, tmp, fs::copy_options::overwrite_existing, ec);
    if (!ec) fs::rename(tmp, to, ec);
    if (!ec) {
      fs::remove(from, ec);
      return;
    }
    std::error_code ignore;
    fs::remove(tmp, ignore);
  }
  throw OutputError("cannot move '" + from.string() + "' to '" + to.string() + "': " + ec.message());
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// OutputDir

OutputDir::OutputDir(const fs::path& out) : out_(normalised_absolute(out)) {
  std::error_code ec;
  if (fs::exists(out_, ec)) {
    if (!fs::is_directory(out_, ec)) {
      throw OutputPathError("output folder '" + out_.string() + "' exists and is not a folder");
    }
    check_writable_folder(out_, out_);
  }
  fs::path base = nearest_existing_ancestor(out_);
  if (fs::is_directory(out_, ec) && ::access(base.c_str(), W_OK | X_OK) != 0) {
    // The parent is read-only but --out itself is writable (e.g. `--out .` in a folder whose
    // parent belongs to someone else): stage inside --out, still on the same file system.
    base = out_;
  }
  check_writable_folder(base, out_);
  remove_stale_staging(base, out_.filename().string());
  staging_ = base / hidden_name(out_.filename().string(), ".staging-");
  if (!fs::create_directory(staging_, ec) || ec) {
    const std::string reason = ec ? ec.message() : "already exists";
    staging_.clear();
    throw OutputError("cannot create the staging folder for '" + out_.string() + "' in '" +
                      base.string() + "': " + reason);
  }
}

OutputDir::OutputDir(OutputDir&& other) noexcept
    : out_(std::move(other.out_)),
      staging_(std::move(other.staging_)),
      committed_(other.committed_),
      committed_files_(std::move(other.committed_files_)) {
  other.staging_.clear();
  other.committed_ = true;
}

OutputDir::~OutputDir() {
  if (!committed_ && !staging_.empty()) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

fs::path OutputDir::file(std::string_view relative) const {
  const fs::path rel = fs::path(relative).lexically_normal();
  const bool escapes = std::any_of(rel.begin(), rel.end(), [](const fs::path& c) {
    return c == "..";
  });
  if (relative.empty() || rel.is_absolute() || escapes || rel.filename().empty()) {
    throw std::invalid_argument("OutputDir::file: '" + std::string(relative) +
                                "' must be a relative file path inside the output folder");
  }
  if (committed_) throw std::logic_error("OutputDir::file after commit(): " + std::string(relative));
  const fs::path p = staging_ / rel;
  std::error_code ec;
  fs::create_directories(p.parent_path(), ec);
  if (ec) {
    throw OutputError("cannot create '" + p.parent_path().string() + "': " + ec.message());
  }
  return p;
}

void OutputDir::commit() {
  if (committed_) throw std::logic_error("OutputDir::commit called twice for " + out_.string());
  std::error_code ec;
  std::vector<fs::path> files;
  for (auto it = fs::recursive_directory_iterator(staging_, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (it->is_regular_file()) files.push_back(fs::relative(it->path(), staging_));
  }
  if (ec) throw OutputError("cannot list '" + staging_.string() + "': " + ec.message());
  std::sort(files.begin(), files.end());

  // Check every target first, so that a conflict leaves --out untouched.
  for (const fs::path& rel : files) {
    for (fs::path p = out_ / rel; p != out_; p = p.parent_path()) {
      const bool is_leaf = p == out_ / rel;
      if (fs::exists(p, ec) && (is_leaf ? fs::is_directory(p, ec) : !fs::is_directory(p, ec))) {
        throw OutputError("cannot write '" + (out_ / rel).string() + "': '" + p.string() +
                          (is_leaf ? "' is a folder" : "' is not a folder"));
      }
    }
  }
  fs::create_directories(out_, ec);
  if (ec) throw OutputError("cannot create '" + out_.string() + "': " + ec.message());
  for (const fs::path& rel : files) {
    const fs::path target = out_ / rel;
    fs::create_directories(target.parent_path(), ec);
    if (ec) {
      throw OutputError("cannot create '" + target.parent_path().string() + "': " + ec.message());
    }
    move_file(staging_ / rel, target);
  }
  committed_ = true;
  committed_files_ = std::move(files);
  fs::remove_all(staging_, ec);
}

// ---------------------------------------------------------------------------------------------
// OutputFile

OutputFile::OutputFile(const fs::path& target) : target_(normalised_absolute(target)) {
  std::error_code ec;
  if (fs::is_directory(target_, ec)) {
    throw OutputPathError("output file '" + target_.string() + "' is a folder");
  }
  const fs::path base = fs::exists(target_.parent_path(), ec) ? target_.parent_path()
                                                              : nearest_existing_ancestor(target_);
  check_writable_folder(base, target_);
  temp_ = base / hidden_name(target_.stem().string(), ".tmp-", target_.extension().string());
}

OutputFile::~OutputFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void OutputFile::commit() {
  if (committed_) throw std::logic_error("OutputFile::commit called twice for " + target_.string());
  std::error_code ec;
  if (!fs::is_regular_file(temp_, ec)) {
    throw OutputError("cannot commit '" + target_.string() + "': nothing was written to '" +
                      temp_.string() + "'");
  }
  fs::create_directories(target_.parent_path(), ec);
  if (ec) {
    throw OutputError("cannot create '" + target_.parent_path().string() + "': " + ec.message());
  }
  move_file(temp_, target_);
  committed_ = true;
}

// ---------------------------------------------------------------------------------------------

void write_text_file(const fs::path& path, std::string_view content) {
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  const fs::path tmp = dir / hidden_name(path.filename().string(), ".tmp-");
  auto fail = [&](int e) {
    std::error_code ignore;
    fs::remove(tmp, ignore);
    throw OutputError("cannot write '" + path.string() + "': " + errno_text(e));
  };
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) fail(errno);
  const std::size_t n = std::fwrite(content.data(), 1, content.size(), f);
  const int write_errno = errno;
  if (n != content.size()) {
    std::fclose(f);
    fail(write_errno);
  }
  if (std::fclose(f) != 0) fail(errno);
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw OutputError("cannot write '" + path.string() + "': " + ec.message());
  }
}

void install_interrupt_handlers() {
  if (!g_handlers_installed.load()) {
    g_hup_ignored = was_ignored(SIGHUP);
    g_pipe_ignored = was_ignored(SIGPIPE);
  }
  g_handlers_installed.store(true);
  install_handlers_now();
}

bool interrupted() { return g_signal.load() != 0; }
int interrupt_signal() { return g_signal.load(); }
void request_interrupt(int signal_number) { g_signal.store(signal_number); }

void clear_interrupt() {
  g_signal.store(0);
  if (g_handlers_installed.load()) install_handlers_now();
}

}  // namespace otsimu
