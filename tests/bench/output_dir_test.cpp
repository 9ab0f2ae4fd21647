#include <catch2/catch.hpp>

#include <stdlib.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "bench/io/output_dir.hpp"
#include "tests/support/temp_dir.hpp"

using otsimu::testing::TempDir;

using namespace otsimu;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void spit(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

std::size_t entries(const fs::path& dir) {
  return static_cast<std::size_t>(
      std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

}  // namespace

TEST_CASE("Without commit nothing appears and the staging folder is removed", "[output_dir]") {
  TempDir root;
  const fs::path out = root.path / "results";
  {
    OutputDir od(out);
    CHECK(fs::is_directory(od.staging()));
    CHECK(od.staging().parent_path() == root.path);  // a sibling: the final moves are renames
    write_text_file(od.file("summary.json"), "{}");
    write_text_file(od.file("plots/error.png"), "png");
    CHECK_FALSE(fs::exists(out));
  }
  CHECK_FALSE(fs::exists(out));
  CHECK(entries(root.path) == 0);

  // The same when an exception unwinds through the command.
  try {
    OutputDir od(out);
    write_text_file(od.file("runs.csv"), "a,b\n");
    throw std::runtime_error("scenario error");
  } catch (const std::runtime_error&) {
  }
  CHECK(entries(root.path) == 0);
}

TEST_CASE("commit() moves the files into --out, creating it and subfolders", "[output_dir]") {
  TempDir root;
  const fs::path out = root.path / "a" / "b" / "results";  // two missing levels
  OutputDir od(out);
  CHECK(od.staging().parent_path() == root.path);  // nearest existing ancestor
  write_text_file(od.file("summary.json"), "{\"ok\": true}");
  write_text_file(od.file("plots/error.png"), "png");
  od.commit();
  CHECK(slurp(out / "summary.json") == "{\"ok\": true}");
  CHECK(slurp(out / "plots" / "error.png") == "png");
  CHECK(od.committed_files() ==
        std::vector<fs::path>{fs::path("plots/error.png"), fs::path("summary.json")});
  CHECK_FALSE(fs::exists(od.staging()));
  CHECK(entries(root.path) == 1);  // just "a"
  CHECK_THROWS_AS(od.commit(), std::logic_error);
}

TEST_CASE("Files already in --out survive an aborted run unchanged", "[output_dir]") {
  TempDir root;
  const fs::path out = root.path / "results";
  fs::create_directory(out);
  spit(out / "summary.json", "old summary");
  spit(out / "notes.txt", "mine");
  {
    OutputDir od(out);
    write_text_file(od.file("summary.json"), "new summary");
    // Interrupted: no commit.
  }
  CHECK(slurp(out / "summary.json") == "old summary");
  CHECK(slurp(out / "notes.txt") == "mine");
  CHECK(entries(out) == 2);
  CHECK(entries(root.path) == 1);

  // A committed run replaces the files it writes and leaves the others alone.
  OutputDir od(out);
  write_text_file(od.file("summary.json"), "new summary");
  od.commit();
  CHECK(slurp(out / "summary.json") == "new summary");
  CHECK(slurp(out / "notes.txt") == "mine");
}

TEST_CASE("A target that is a folder stops the commit before anything moves", "[output_dir]") {
  TempDir root;
  const fs::path out = root.path / "results";
  fs::create_directories(out / "b.txt");  // a folder where a file must go
  OutputDir od(out);
  write_text_file(od.file("a.txt"), "a");
  write_text_file(od.file("b.txt"), "b");
  CHECK_THROWS_WITH(od.commit(), Catch::Contains("b.txt") && Catch::Contains("is a folder"));
  CHECK_FALSE(fs::exists(out / "a.txt"));  // checked first: nothing was moved
}

TEST_CASE("Unwritable locations are clear errors naming the path", "[output_dir]") {
  TempDir root;
  const fs::path file = root.path / "plain.txt";
  spit(file, "x");
  // --out names an existing file.
  CHECK_THROWS_WITH(OutputDir(file), Catch::Contains(file.string()) &&
                                         Catch::Contains("exists and is not a folder"));
  // --out below a file.
  CHECK_THROWS_WITH(OutputDir(file / "sub"), Catch::Contains(file.string()) &&
                                                 Catch::Contains("is not a folder"));
  CHECK_THROWS_WITH(write_text_file(root.path / "missing" / "f.txt", "x"),
                    Catch::Contains("missing/f.txt") && Catch::Contains("No such file or directory"));
  // Permission bits do not stop root, so this part only runs as a normal user.
  if (::geteuid() != 0) {
    const fs::path ro = root.path / "ro";
    fs::create_directory(ro);
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
    CHECK_THROWS_WITH(OutputDir(ro / "out"), Catch::Contains(ro.string()) &&
                                                 Catch::Contains("Permission denied"));
  }
}

TEST_CASE("file() keeps paths inside the output folder", "[output_dir]") {
  TempDir root;
  OutputDir od(root.path / "out");
  CHECK_THROWS_AS(od.file("../escape.txt"), std::invalid_argument);
  CHECK_THROWS_AS(od.file("/etc/passwd"), std::invalid_argument);
  CHECK_THROWS_AS(od.file(""), std::invalid_argument);
  CHECK(od.file("a/../b.txt") == od.staging() / "b.txt");
}

TEST_CASE("OutputFile replaces its target only on commit", "[output_dir]") {
  TempDir root;
  const fs::path target = root.path / "clip.mp4";
  spit(target, "old");
  {
    OutputFile f(target);
    CHECK(f.temp_path().extension() == ".mp4");  // tools pick the format from it
    spit(f.temp_path(), "partial");
  }
  CHECK(slurp(target) == "old");
  CHECK(entries(root.path) == 1);
  OutputFile f(target);
  spit(f.temp_path(), "new");
  f.commit();
  CHECK(slurp(target) == "new");
  CHECK(entries(root.path) == 1);
}

TEST_CASE("SIGINT sets the interrupted flag instead of killing the process", "[output_dir]") {
  clear_interrupt();
  CHECK_FALSE(interrupted());
  install_interrupt_handlers();
  std::raise(SIGINT);  // handled synchronously in this thread
  CHECK(interrupted());
  CHECK(interrupt_signal() == SIGINT);
  clear_interrupt();  // re-arms the one-shot handler
  CHECK_FALSE(interrupted());
  std::raise(SIGTERM);
  CHECK(interrupt_signal() == SIGTERM);
  clear_interrupt();
  request_interrupt();
  CHECK(interrupted());
  clear_interrupt();
}

TEST_CASE("SIGHUP and SIGPIPE set the interrupted flag too", "[output_dir]") {
  clear_interrupt();
  install_interrupt_handlers();
  std::raise(SIGHUP);
  CHECK(interrupt_signal() == SIGHUP);
  clear_interrupt();
  std::raise(SIGPIPE);
  CHECK(interrupt_signal() == SIGPIPE);
  clear_interrupt();
  std::raise(SIGPIPE);  // not one-shot: a second closed-pipe write must not kill either
  CHECK(interrupt_signal() == SIGPIPE);
  clear_interrupt();
}

TEST_CASE("An unusable --out is an OutputPathError (bad input), found at construction", "[output_dir]") {
  TempDir dir;
  spit(dir.path / "file", "x");
  CHECK_THROWS_AS(OutputDir(dir.path / "file"), OutputPathError);
  CHECK_THROWS_AS(OutputDir(dir.path / "file" / "sub"), OutputPathError);
  CHECK_THROWS_AS(OutputDir(""), OutputPathError);
  CHECK_THROWS_AS(OutputDir("/dev/null"), OutputPathError);
  CHECK(slurp(dir.path / "file") == "x");
}

TEST_CASE("Staging folders of processes that are gone are removed by the next run", "[output_dir]") {
  TempDir dir;
  // A pid that is surely gone: a child that has exited and been reaped.
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  REQUIRE(child > 0);
  int status = 0;
  ::waitpid(child, &status, 0);
  const fs::path stale = dir.path / (".out.staging-" + std::to_string(child) + "-0");
  const fs::path alive = dir.path / (".out.staging-" + std::to_string(::getppid()) + "-0");
  const fs::path other = dir.path / (".other.staging-" + std::to_string(child) + "-0");
  for (const fs::path& p : {stale, alive, other}) fs::create_directories(p / "plots");
  {
    OutputDir out(dir.path / "out");
    spit(out.file("a.txt"), "a");
    out.commit();
  }
  CHECK_FALSE(fs::exists(stale));
  CHECK(fs::exists(alive));  // its process still runs
  CHECK(fs::exists(other));  // another --out's
  CHECK(slurp(dir.path / "out" / "a.txt") == "a");
}
