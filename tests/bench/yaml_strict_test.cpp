#include <catch2/catch.hpp>

#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "bench/scenario/yaml_strict.hpp"
#include "tests/support/temp_dir.hpp"

using otsimu::testing::TempDir;

using namespace otsimu;
namespace fs = std::filesystem;

namespace {

enum class FilterKind { kPaper, kEskf, kGyro };

YamlReader read(const std::string& text, const std::string& name = "scenarios/x.yaml") {
  return YamlReader(parse_yaml_string(text, name));
}

// Runs `f` and returns the ConfigError it must throw.
template <class F>
ConfigError config_error(F&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e;
  }
  FAIL("no ConfigError thrown");
  throw std::logic_error("unreachable");
}

}  // namespace

TEST_CASE("Unknown keys name file, line, column, key path and the closest known key",
          "[yaml_strict]") {
  const std::string text =
      "ots:\n"
      "  fle_rms_mm: 0.25\n"
      "  fle_rms: 3\n";
  const YamlReader root = read(text);
  const YamlReader ots = root.child("ots");
  CHECK(ots.get<double>("fle_rms_mm", 0.0, Range::at_least(0)) == 0.25);
  const ConfigError e = config_error([&] { root.finish(); });
  // `fle_rms` starts line 3 after two spaces of indentation: 1-based column 3.
  CHECK(e.file() == "scenarios/x.yaml");
  CHECK(e.line() == 3);
  CHECK(e.column() == 3);
  CHECK(e.key_path() == "ots.fle_rms");
  CHECK(std::string(e.what()) ==
        "scenarios/x.yaml:3:3: ots.fle_rms: unknown key; did you mean 'fle_rms_mm'?");
}

TEST_CASE("An unknown key far from every known key lists the known keys", "[yaml_strict]") {
  const YamlReader root = read("runs: 3\nzzzzzz: 1\n");
  CHECK(root.get<int>("runs", 1) == 3);
  CHECK(root.get<double>("duration_s", 1.0) == 1.0);
  const ConfigError e = config_error([&] { root.finish(); });
  CHECK(e.line() == 2);
  CHECK(e.message() == "unknown key (known keys: runs, duration_s)");
}

TEST_CASE("Type and range errors state what was expected and what was given", "[yaml_strict]") {
  const std::string text =
      "ots:\n"
      "  fle_rms_mm: abc\n"     // line 2
      "  latency_s: -1\n"       // line 3
      "  rate_hz: 0\n"          // line 4
      "runs: 2.5\n"             // line 5
      "verbose: yes\n"          // line 6
      "quoted: \"1.5\"\n"       // line 7
      "filter: ekf\n"           // line 8
      "gravity: [0, 1]\n"       // line 9
      "offset: [0, x, 1]\n"     // line 10
      "seed: -4\n"              // line 11
      "small: 3000000000\n";    // line 12
  const YamlReader root = read(text);
  const YamlReader ots = root.child("ots");

  // "  fle_rms_mm: " is 14 characters, so the value starts at column 15.
  ConfigError e = config_error([&] { ots.require<double>("fle_rms_mm", Range::at_least(0)); });
  CHECK(std::string(e.what()) ==
        "scenarios/x.yaml:2:15: ots.fle_rms_mm: expected a number >= 0, got \"abc\"");
  e = config_error([&] { ots.get<double>("latency_s", 0.0, Range::at_least(0)); });
  CHECK(e.line() == 3);
  CHECK(e.message() == "expected a number >= 0, got -1");
  e = config_error([&] { ots.get<double>("rate_hz", 20.0, Range::positive()); });
  CHECK(e.message() == "expected a number > 0, got 0");
  e = config_error([&] { root.require<int>("runs", Range::at_least(1)); });
  CHECK(e.message() == "expected an integer >= 1, got 2.5");
  CHECK(e.key_path() == "runs");
  e = config_error([&] { root.get<bool>("verbose", false); });
  CHECK(e.message() == "expected true or false, got \"yes\"");
  // A quoted scalar is a string, never a number.
  e = config_error([&] { root.require<double>("quoted"); });
  CHECK(e.message() == "expected a number, got \"1.5\"");
  CHECK(root.require<std::string>("quoted") == "1.5");
  e = config_error([&] {
    root.require_enum<FilterKind>("filter", {{"paper", FilterKind::kPaper},
                                             {"eskf", FilterKind::kEskf},
                                             {"gyro", FilterKind::kGyro}});
  });
  CHECK(e.message() == "expected one of {paper, eskf, gyro}, got \"ekf\"; did you mean 'eskf'?");
  CHECK(e.line() == 8);
  e = config_error([&] { root.require<Vec3>("gravity"); });
  CHECK(e.message() == "expected a sequence of 3 numbers, got a sequence of 2 items");
  e = config_error([&] { root.require<Vec3>("offset"); });
  CHECK(e.key_path() == "offset[1]");
  CHECK(e.message() == "expected a number, got \"x\"");
  // "offset: [0, " is 12 characters: the element x is at column 13.
  CHECK(e.column() == 13);
  e = config_error([&] { root.require<std::uint64_t>("seed"); });
  CHECK(e.message() == "expected a non-negative integer, got -4");
  e = config_error([&] { root.require<int>("small"); });
  CHECK(e.message() == "expected an integer that fits 32 bits, got 3000000000");
  CHECK(root.require<std::int64_t>("small") == 3000000000LL);
}

TEST_CASE("Typed values, defaults and explicit nulls", "[yaml_strict]") {
  const std::string text =
      "name: table4\n"
      "runs: 100\n"
      "enabled: true\n"
      "gain: 1.5e-3\n"
      "axis: [0, 0, 1]\n"
      "rates: [0.1, 0.2]\n"
      "names: [a, b]\n"
      "poses: [[1, 0, 0], [0, 1, 0]]\n"
      "latency_s: ~\n"
      "filter: gyro\n"
      "stage:\n";
  const YamlReader r = read(text);
  CHECK(r.require<std::string>("name") == "table4");
  CHECK(r.require<int>("runs", Range::at_least(1)) == 100);
  CHECK(r.require<bool>("enabled"));
  CHECK(r.require<double>("gain") == 1.5e-3);
  CHECK(r.require<Vec3>("axis") == Vec3(0, 0, 1));
  CHECK(r.require<std::vector<double>>("rates") == std::vector<double>{0.1, 0.2});
  CHECK(r.require<std::vector<std::string>>("names") == std::vector<std::string>{"a", "b"});
  const auto poses = r.require<std::vector<Vec3>>("poses");
  REQUIRE(poses.size() == 2);
  CHECK(poses[1] == Vec3(0, 1, 0));
  // An explicit null is "not given" for optional getters, an error for required ones.
  CHECK(r.get<double>("latency_s", 0.002) == 0.002);
  CHECK_FALSE(r.maybe<double>("latency_s").has_value());
  CHECK(r.get_enum("filter", FilterKind::kEskf,
                   {{"paper", FilterKind::kPaper}, {"eskf", FilterKind::kEskf},
                    {"gyro", FilterKind::kGyro}}) == FilterKind::kGyro);
  CHECK(r.get<double>("absent", 7.0) == 7.0);
  // `stage:` with nothing below reads as an empty mapping.
  const YamlReader stage = r.child("stage");
  CHECK(stage.get<double>("amplitude_deg", 10.0) == 10.0);
  r.finish();

  const ConfigError e = config_error([&] { r.require<double>("missing_key"); });
  CHECK(e.key_path() == "missing_key");
  CHECK(e.message() == "missing required key");
}

TEST_CASE("Sequences of mappings carry indices in key paths and are checked by finish()",
          "[yaml_strict]") {
  const std::string text =
      "occlusions:\n"
      "  - {start_s: 1, end_s: 6}\n"
      "  - {start_s: 8, edn_s: 9}\n";
  const YamlReader root = read(text);
  const auto windows = root.get_maps("occlusions");
  REQUIRE(windows.size() == 2);
  CHECK(windows[0].require<double>("start_s") == 1.0);
  CHECK(windows[0].require<double>("end_s") == 6.0);
  CHECK(windows[1].require<double>("start_s") == 8.0);
  CHECK(windows[1].get<double>("end_s", -1.0) == -1.0);
  const ConfigError e = config_error([&] { root.finish(); });
  CHECK(e.key_path() == "occlusions[1].edn_s");
  CHECK(e.line() == 3);
  CHECK(e.message() == "unknown key; did you mean 'end_s'?");
  CHECK(root.get_maps("absent").empty());

  // Cross-field checks point at the offending value.
  const ConfigError f = config_error([&] { windows[0].fail_at("end_s", "must exceed start_s"); });
  CHECK(f.key_path() == "occlusions[0].end_s");
  CHECK(f.line() == 2);
}

TEST_CASE("Keys never read are unknown, also whole sections", "[yaml_strict]") {
  const YamlReader root = read("runs: 1\nfilters:\n  eskf: {}\n");
  CHECK(root.get<int>("runs", 0) == 1);
  const ConfigError e = config_error([&] { root.finish(); });
  CHECK(e.key_path() == "filters");
  // User-chosen keys can be listed, and each one read.
  const YamlReader filters = root.child("filters");
  CHECK(filters.keys() == std::vector<std::string>{"eskf"});
  CHECK_THROWS_AS(root.finish(), ConfigError);  // filters.eskf not read yet
  for (const std::string& k : filters.keys()) filters.child(k);
  CHECK_NOTHROW(root.finish());
}

TEST_CASE("Malformed YAML and duplicate keys are errors with positions", "[yaml_strict]") {
  ConfigError e = config_error([] { parse_yaml_string("a: [1, 2\nb: 3\n", "bad.yaml"); });
  CHECK(e.file() == "bad.yaml");
  CHECK(e.line() == 2);  // yaml-cpp notices the unclosed flow sequence on the next line
  CHECK(e.message().rfind("YAML syntax error: ", 0) == 0);
  e = config_error([] { parse_yaml_string("a: 1\n b: 2\n", "bad.yaml"); });
  CHECK(e.line() == 2);
  e = config_error([] { parse_yaml_string("runs: 1\nseed: 2\nruns: 3\n", "dup.yaml"); });
  CHECK(e.line() == 3);
  CHECK(e.key_path() == "runs");
  CHECK(e.message() == "duplicate key (first given at line 1)");
  // The top level must be a mapping.
  e = config_error([] { read("- 1\n- 2\n"); });
  CHECK(e.message() == "expected a mapping, got a sequence of 2 items");
}

TEST_CASE("Large mappings: duplicates found and includes merged as in small ones", "[yaml_strict]") {
  // Past 32 members the builder looks keys up in an index (hostile files of 150 000 keys): the
  // same duplicate, at the same lines, and the same merge as the linear search gives.
  // "  k<i>: <v>" lines (appended piecewise: "k" + std::to_string(i) trips a false -Wrestrict in g++ 12).
  const auto entry = [](std::string& to, const char* indent, int i, int v) {
    to.append(indent).append("k").append(std::to_string(i)).append(": ").append(std::to_string(v)).append("\n");
  };
  std::string text;
  for (int i = 0; i < 50; ++i) entry(text, "", i, i);
  ConfigError e = config_error([&] { parse_yaml_string(text + "k3: 0\n", "dup.yaml"); });
  CHECK(e.line() == 51);
  CHECK(e.key_path() == "k3");
  CHECK(e.message() == "duplicate key (first given at line 4)");
  e = config_error([&] { parse_yaml_string(text + "k49: 0\n", "dup.yaml"); });
  CHECK(e.message() == "duplicate key (first given at line 50)");
  CHECK_NOTHROW(parse_yaml_string(text + "k50: 0\n", "ok.yaml"));

  TempDir dir;
  std::string fragment = "m:\n";
  for (int i = 25; i < 75; ++i) entry(fragment, "  ", i, -1);
  fragment += "  sub: {a: 1, b: 1}\n";
  dir.write("frag.yaml", fragment);
  std::string own = "include: frag.yaml\nm:\n";
  for (int i = 0; i < 50; ++i) entry(own, "  ", i, i);
  own += "  sub: {b: 2}\n";
  const YamlReader m = YamlReader::from_file(dir.write("own.yaml", own)).child("m");
  CHECK(m.require<int>("k0") == 0);              // own only
  CHECK(m.require<int>("k30") == 30);            // both: own wins
  CHECK(m.require<int>("k74") == -1);            // fragment only
  CHECK(m.child("sub").require<int>("a") == 1);  // nested mappings still merge
  CHECK(m.child("sub").require<int>("b") == 2);
  // Own keys in their order, then the fragment's own ones appended in theirs.
  const std::vector<std::string> keys = m.keys();
  REQUIRE(keys.size() == 76);
  CHECK(keys[0] == "k0");
  CHECK(keys[49] == "k49");
  CHECK(keys[50] == "sub");
  CHECK(keys[51] == "k50");
  CHECK(keys[75] == "k74");
}

TEST_CASE("A missing file is an error naming the file", "[yaml_strict]") {
  const fs::path missing = "/nonexistent/otsimu/none.yaml";
  const ConfigError e = config_error([&] { load_yaml_file(missing); });
  CHECK(e.file() == missing.string());
  CHECK(e.line() == 0);
  CHECK(std::string(e.what()) == missing.string() + ": cannot read file: No such file or directory");
}

TEST_CASE("include merges a fragment underneath: the including file wins", "[yaml_strict]") {
  TempDir dir;
  fs::create_directory(dir.path / "tuned");
  dir.write("tuned/eskf.yaml",
            "filters:\n"
            "  eskf:\n"
            "    gyro_noise: 1.0\n"
            "    bias_rw: 2.0\n"
            "runs: 5\n"
            "seed: 42\n");
  const fs::path scenario = dir.write("scenario.yaml",
                                      "include: tuned/eskf.yaml\n"
                                      "runs: 10\n"
                                      "filters:\n"
                                      "  eskf:\n"
                                      "    gyro_noise: 3.0\n");
  const YamlReader root = YamlReader::from_file(scenario);
  CHECK(root.require<int>("runs") == 10);      // own key wins
  CHECK(root.require<int>("seed") == 42);      // only in the fragment
  const YamlReader eskf = root.child("filters").child("eskf");
  CHECK(eskf.require<double>("gyro_noise") == 3.0);  // nested own key wins
  CHECK(eskf.require<double>("bias_rw") == 2.0);     // nested key from the fragment
  CHECK_FALSE(root.has("include"));
  root.finish();
  // Values from the fragment keep their own file and line.
  CHECK(eskf.location_of("bias_rw").file == (dir.path / "tuned/eskf.yaml").string());
  CHECK(eskf.location_of("bias_rw").line == 4);
  CHECK(eskf.location_of("gyro_noise").file == scenario.string());

  // A list of includes: later ones win over earlier ones.
  dir.write("a.yaml", "x: 1\ny: 1\n");
  dir.write("b.yaml", "y: 2\n");
  const YamlReader both = YamlReader::from_file(dir.write("both.yaml", "include: [a.yaml, b.yaml]\n"));
  CHECK(both.require<int>("x") == 1);
  CHECK(both.require<int>("y") == 2);
}

TEST_CASE("Errors inside an included file name that file", "[yaml_strict]") {
  TempDir dir;
  const fs::path frag = dir.write("frag.yaml", "gain: 1\nbias_rw: abc\ntypo_key: 1\n");
  const fs::path top = dir.write("top.yaml", "include: frag.yaml\nruns: 1\n");
  const YamlReader root = YamlReader::from_file(top);
  ConfigError e = config_error([&] { root.require<double>("bias_rw"); });
  CHECK(e.file() == frag.string());
  CHECK(e.line() == 2);
  root.get<double>("gain", 0.0);
  root.get<int>("runs", 0);
  e = config_error([&] { root.finish(); });
  CHECK(e.file() == frag.string());
  CHECK(e.key_path() == "typo_key");
  CHECK(e.line() == 3);

  // Syntax error in the fragment.
  dir.write("broken.yaml", "a: [1,\n");
  e = config_error([&] { load_yaml_file(dir.write("t2.yaml", "include: broken.yaml\n")); });
  CHECK(e.file() == (dir.path / "broken.yaml").string());
  CHECK(e.message().rfind("YAML syntax error", 0) == 0);

  // A missing fragment: the error points at the include line and names the missing file.
  const fs::path t3 = dir.write("t3.yaml", "runs: 1\ninclude: nothere.yaml\n");
  e = config_error([&] { load_yaml_file(t3); });
  CHECK(e.file() == t3.string());
  CHECK(e.line() == 2);
  CHECK(e.message().find("nothere.yaml") != std::string::npos);
  CHECK(e.message().find("No such file or directory") != std::string::npos);

  // A fragment that is not a mapping, and an include cycle.
  dir.write("list.yaml", "- 1\n");
  e = config_error([&] { load_yaml_file(dir.write("t4.yaml", "include: list.yaml\n")); });
  CHECK(e.file() == (dir.path / "list.yaml").string());
  dir.write("c1.yaml", "include: c2.yaml\n");
  dir.write("c2.yaml", "include: c1.yaml\n");
  e = config_error([&] { load_yaml_file(dir.path / "c1.yaml"); });
  CHECK(e.message() == "include cycle: c1.yaml -> c2.yaml -> c1.yaml");
}

TEST_CASE("Range descriptions", "[yaml_strict]") {
  CHECK(Range::any().describe().empty());
  CHECK(Range::at_least(0).describe() == ">= 0");
  CHECK(Range::positive().describe() == "> 0");
  CHECK(Range::at_most(1.5).describe() == "<= 1.5");
  CHECK(Range::between(0, 1).describe() == "in [0, 1]");
  CHECK(Range::between(0, 1).contains(1.0));
  CHECK_FALSE(Range::positive().contains(0.0));
  CHECK_FALSE(Range::any().contains(std::nan("")));
}

TEST_CASE("Hostile YAML: alias cycles, alias bombs and deep nesting are errors, not crashes",
          "[yaml_strict]") {
  // A self-referencing alias is a cycle in yaml-cpp's node graph.
  ConfigError e = config_error([] { parse_yaml_string("name: r\na: &a [*a]\n", "r.yaml", "."); });
  CHECK(e.file() == "r.yaml");
  CHECK(e.message().find("nested deeper than") != std::string::npos);
  // "Billion laughs": nine levels of ten aliases each.
  std::string bomb = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i <= 9; ++i) {
    const std::string p = "*a" + std::to_string(i - 1);
    bomb += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [" + p + ", " + p + ", " + p +
            ", " + p + ", " + p + ", " + p + ", " + p + ", " + p + ", " + p + ", " + p + "]\n";
  }
  e = config_error([&] { parse_yaml_string(bomb, "lol.yaml", "."); });
  CHECK(e.message().find("nodes once aliases are expanded") != std::string::npos);
  // 10 000 levels of flow nesting: yaml-cpp's own guard, with a message that says so.
  const std::string deep = "a: " + std::string(10000, '[') + std::string(10000, ']') + "\n";
  e = config_error([&] { parse_yaml_string(deep, "deep.yaml", "."); });
  CHECK(e.message().find("nested too deeply") != std::string::npos);
  // 100 levels: below yaml-cpp's guard, above ours.
  const std::string hundred = "a: " + std::string(100, '[') + std::string(100, ']') + "\n";
  e = config_error([&] { parse_yaml_string(hundred, "h.yaml", "."); });
  CHECK(e.message().find("nested deeper than 64") != std::string::npos);
}

TEST_CASE("Hostile YAML: a second document is an error", "[yaml_strict]") {
  const ConfigError e =
      config_error([] { parse_yaml_string("runs: 1\n---\nruns: 2\n", "two.yaml", "."); });
  CHECK(e.line() == 3);
  CHECK(e.message().find("second YAML document") != std::string::npos);
  // One document with an explicit start marker is fine.
  CHECK(read("---\nruns: 1\n").require<int>("runs") == 1);
}

TEST_CASE("Hostile YAML: a ',' where a block node starts is an error, not an endless parse", "[yaml_strict]") {
  // Found by fuzz/fuzz_kalibr_imu, fuzz_replay_calibration and fuzz_scenario (reproducers in
  // fuzz/regressions/): yaml-cpp 0.7 never returns from these, allocating as it goes.
  for (const char* text : {",", ",Acce", " ,a", "\"x\",a", "name: x\n\"y\",z\n"}) {
    const ConfigError e = config_error([&] { parse_yaml_string(text, "comma.yaml", "."); });
    CHECK(e.file() == "comma.yaml");
    CHECK(e.line() >= 1);
  }
  CHECK(read("a, b: 1\n").require<int>("a, b") == 1);  // a ',' inside a plain scalar is fine
}

TEST_CASE("Hostile YAML: only regular files of bounded size are read", "[yaml_strict]") {
  TempDir dir;
  // Devices and directories end at once instead of reading forever.
  ConfigError e = config_error([] { load_yaml_file("/dev/zero"); });
  CHECK(e.message() == "cannot read file: not a regular file");
  e = config_error([&] { load_yaml_file(dir.path); });
  CHECK(e.message() == "cannot read file: is a directory");
  // A symlink loop.
  fs::create_symlink(dir.path / "loop.yaml", dir.path / "loop.yaml");
  e = config_error([&] { load_yaml_file(dir.path / "loop.yaml"); });
  CHECK(e.message().find("symbolic links") != std::string::npos);
  // Larger than the cap (sparse: no disk used).
  {
    std::ofstream big(dir.path / "big.yaml");
  }
  fs::resize_file(dir.path / "big.yaml", kMaxYamlBytes + 1);
  e = config_error([&] { load_yaml_file(dir.path / "big.yaml"); });
  CHECK(e.message().find("MiB limit") != std::string::npos);
}

TEST_CASE("Hostile YAML: includes are YAML files only and never echo other files", "[yaml_strict]") {
  TempDir dir;
  dir.write("secret.txt", "root:$6$hash:19000:0:99999:7:::\n");
  const fs::path top = dir.write("top.yaml", "include: secret.txt\n");
  ConfigError e = config_error([&] { load_yaml_file(top); });
  CHECK(e.file() == top.string());
  CHECK(e.message().find("*.yaml or *.yml") != std::string::npos);
  CHECK(std::string(e.what()).find("hash") == std::string::npos);
  e = config_error([&] { load_yaml_file(dir.write("dev.yaml", "include: /dev/zero\n")); });
  CHECK(e.message().find("*.yaml or *.yml") != std::string::npos);
  // A long or binary scalar is cut and escaped in messages.
  const YamlReader r = read("x: \"" + std::string(500, 'a') + "\"\ny: \"\\xff\\x01\"\n");
  e = config_error([&] { r.require<double>("x"); });
  CHECK(e.message().size() < 200);
  e = config_error([&] { r.require<double>("y"); });
  CHECK(e.message().find("\\xC3\\xBF\\x01") != std::string::npos);
}
