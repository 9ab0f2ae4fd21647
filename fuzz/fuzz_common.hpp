#pragma once
// Shared by the libFuzzer harnesses (fuzz/README section of the top README): a per-process
// scratch directory for the loaders that read a path, and the input as text.
//
// Every harness catches the error types its loader documents and nothing else: any other
// exception escapes LLVMFuzzerTestOneInput, libFuzzer reports it as a crash ("deadly signal"
// after std::terminate), and that is a finding, as is a sanitizer report, a leak, a timeout or
// an allocation beyond -rss_limit_mb.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>

namespace otsimu::fuzz {

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// $TMPDIR (else /dev/shm, else /tmp)/otsimu-fuzz-<harness>-<pid>/, made on first use and removed
// when the process exits. Includes and `kalibr:` names in a scenario resolve against it, so a
// relative name reaches only files the harness wrote there.
inline const std::filesystem::path& scratch_dir(const char* harness) {
  static const std::filesystem::path dir = [&] {
    std::filesystem::path base = "/tmp";
    if (const char* t = std::getenv("TMPDIR"); t && *t) {
      base = t;
    } else if (std::error_code ec; std::filesystem::is_directory("/dev/shm", ec)) {
      base = "/dev/shm";
    }
    std::filesystem::path d = base / ("otsimu-fuzz-" + std::string(harness) + "-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  static const bool cleanup = [] {
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    });
    return true;
  }();
  (void)cleanup;
  return dir;
}

// Writes `bytes` to scratch_dir(harness)/name (truncating) and returns the path.
inline std::filesystem::path write_scratch(const char* harness, const std::string& name, std::string_view bytes) {
  std::filesystem::path p = scratch_dir(harness) / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) std::abort();  // the harness itself failed: not a finding about the loader
  return p;
}

// A contract of the loader that does not hold: a finding (abort, so libFuzzer keeps the input).
[[noreturn]] inline void finding(const char* what) {
  std::fprintf(stderr, "fuzz finding: %s\n", what);
  std::abort();
}

}  // namespace otsimu::fuzz
