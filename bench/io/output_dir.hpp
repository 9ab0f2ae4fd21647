#pragma once
// Nothing half-written: a command's output files are staged in a hidden sibling folder of `--out`
// and moved into place only on commit(). An error, an exception or Ctrl-C before commit() leaves
// `--out` exactly as it was (and does not create it).
//
//   install_interrupt_handlers();              // once, in main()
//   OutputDir out(args.get("out"));            // throws OutputError if the place is unwritable
//   write_text_file(out.file("summary.json"), json_pretty(json) + "\n");
//   plot.save_png(out.file("plots/error.png"));  // subfolders are created in the staging area
//   for (...) { if (interrupted()) throw ...; }
//   out.commit();                              // replaces those files in --out, keeps the others
#include <atomic>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace otsimu {

// An output location that cannot be created or written. The message names the path and the
// system's reason (errno text).
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The output path itself cannot be used (empty, a file, under a file, a device such as /dev/null,
// not writable): bad input, found before any work (the command line exits 2, not 3).
class OutputPathError : public OutputError {
 public:
  using OutputError::OutputError;
};

class OutputDir {
 public:
  // Prepares staging for the folder `out` (which need not exist yet). The staging folder is a
  // hidden sibling of `out` (in its nearest existing ancestor, so the final moves are renames on
  // one file system; inside `out` if `out` exists and only it is writable). Throws OutputError if
  // `out` exists and is not a folder, or if the location is not writable.
  explicit OutputDir(const std::filesystem::path& out);
  ~OutputDir();  // removes the staging folder unless committed; never throws
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;
  OutputDir(OutputDir&& other) noexcept;
  OutputDir& operator=(OutputDir&&) = delete;

  // The staging path for `relative` (e.g. "summary.json", "plots/error.png"); creates its parent
  // folders. `relative` must be a relative path without ".." (std::invalid_argument otherwise).
  std::filesystem::path file(std::string_view relative) const;

  // Moves every file written under the staging folder into `out` (created if missing), replacing
  // files of the same name and leaving all other files in `out` alone; then removes the staging
  // folder. Each file is replaced atomically (rename). Throws OutputError on failure, or
  // std::logic_error if called twice.
  void commit();

  bool committed() const { return committed_; }
  const std::filesystem::path& out() const { return out_; }
  const std::filesystem::path& staging() const { return staging_; }
  // The files committed (relative paths, sorted), for a "wrote ..." line on stderr.
  const std::vector<std::filesystem::path>& committed_files() const { return committed_files_; }

 private:
  std::filesystem::path out_;
  std::filesystem::path staging_;
  bool committed_ = false;
  std::vector<std::filesystem::path> committed_files_;
};

// A single output file (e.g. `otsimu render --out clip.mp4`): write to temp_path(), then commit()
// renames it over the target. Without commit the temporary file is removed.
class OutputFile {
 public:
  explicit OutputFile(const std::filesystem::path& target);  // OutputError if not writable
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  // Temporary path in the target's folder, keeping the target's extension (for tools such as
  // ffmpeg that choose the format from it).
  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& target() const { return target_; }
  void commit();  // OutputError if the temporary file is missing or the rename fails

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

// Writes `content` to `path` via a temporary file in the same folder and a rename, so readers
// never see a partial file. Creates no folders. Throws OutputError naming the path and errno text.
void write_text_file(const std::filesystem::path& path, std::string_view content);

// SIGINT / SIGTERM handling for long runs: the first signal sets a flag that loops poll through
// interrupted(); a second signal gets the default action (terminates), for a user who insists.
// Idempotent. Staging folders of an interrupted run are removed by the destructors as the
// exception unwinds.
void install_interrupt_handlers();
bool interrupted();
int interrupt_signal();  // the signal number received (SIGINT = 2, SIGTERM = 15), 0 if none
// For tests and for a CLI that handles one interruption and carries on.
void request_interrupt(int signal_number = 2);
void clear_interrupt();

}  // namespace otsimu
