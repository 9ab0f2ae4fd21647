// Grids and shards: the cartesian product of a grid, validated like any scenario; the shard split
// covers every (variant, run) pair exactly once, contiguously, and balances the estimated cost.
#include <catch2/catch.hpp>

#include <fstream>
#include <numeric>

#include "bench/scenario/scenario.hpp"
#include "bench/eval/shard.hpp"
#include "bench/scenario/yaml_strict.hpp"
#include "tests/support/temp_dir.hpp"

using namespace otsimu;
using namespace otsimu::bench;

namespace {
const std::filesystem::path kSmall = std::filesystem::path(OTSIMU_SOURCE_DIR) / "tests/cli/data/sweep_small.yaml";
}

TEST_CASE("a grid expands each variant into the cartesian product of its values", "[sweep]") {
  const auto v = load_scenario(kSmall, {parse_grid_arg("occlusion.accumulate_s=3,5"), parse_grid_arg("ots.rate_hz=10,20,40")});
  REQUIRE(v.size() == 2 * 2 * 3);
  CHECK(v[0].label == "window 3 s occlusion.accumulate_s=3 ots.rate_hz=10");
  CHECK(v[1].label == "window 3 s occlusion.accumulate_s=3 ots.rate_hz=20");
  CHECK(v[3].label == "window 3 s occlusion.accumulate_s=5 ots.rate_hz=10");
  CHECK(v[6].label == "window 5 s occlusion.accumulate_s=3 ots.rate_hz=10");
  CHECK(v[11].occlusion.accumulate_s == 5.0);
  CHECK(v[11].ots.rate_hz == 40.0);
  CHECK(v[11].occlusion.window_s == 5.0);
  CHECK(v[11].swept.at("ots.rate_hz").get<double>() == 40.0);
  CHECK(v[11].swept.at("occlusion.window_s").get<double>() == 5.0);
  for (std::size_t i = 0; i < v.size(); ++i) CHECK(v[i].variant_index == i);
}

TEST_CASE("a grid value is validated like the scenario key it sets", "[sweep]") {
  CHECK_THROWS_AS(load_scenario(kSmall, {parse_grid_arg("occlusion.accumulate_s=-1")}), ConfigError);
  CHECK_THROWS_WITH(load_scenario(kSmall, {parse_grid_arg("ots.rat_hz=10")}), Catch::Contains("did you mean"));
  CHECK_THROWS_AS(parse_grid_arg("occlusion.accumulate_s"), std::invalid_argument);
  CHECK_THROWS_AS(parse_grid_arg("occlusion.accumulate_s=1,,2"), std::invalid_argument);
}

TEST_CASE("shards cover every pair once, contiguously, with balanced cost", "[sweep]") {
  const auto v = load_scenario(kSmall, {parse_grid_arg("occlusion.accumulate_s=3,30")});
  std::vector<const Scenario*> flat;
  for (const auto& s : v) flat.push_back(&s);
  const std::vector<int> runs = {7, 3, 11, 5};
  double total = 0, max_cost = 0;
  for (std::size_t i = 0; i < flat.size(); ++i) {
    total += run_cost(*flat[i]) * runs[i];
    max_cost = std::max(max_cost, run_cost(*flat[i]));
  }
  for (int n : {1, 2, 3, 7, 26, 40}) {
    std::vector<std::vector<int>> owner(flat.size());
    for (std::size_t i = 0; i < flat.size(); ++i) owner[i].assign(static_cast<std::size_t>(runs[i]), -1);
    for (int k = 0; k < n; ++k) {
      const auto ranges = shard_ranges(flat, runs, ShardSpec{k, n});
      double cost = 0;
      for (std::size_t i = 0; i < flat.size(); ++i) {
        for (auto r = ranges[i].first; r < ranges[i].end; ++r) {
          CHECK(owner[i][static_cast<std::size_t>(r)] == -1);
          owner[i][static_cast<std::size_t>(r)] = k;
        }
        cost += run_cost(*flat[i]) * static_cast<double>(std::max<std::int64_t>(0, ranges[i].end - ranges[i].first));
      }
      CHECK(std::abs(cost - total / n) <= max_cost + 1e-9);
    }
    // Every pair owned, owners non-decreasing in pair order (contiguous shards).
    int last = 0;
    for (const auto& o : owner)
      for (int k : o) {
        CHECK(k >= last);
        last = k;
      }
  }
}

TEST_CASE("shard specs are I/N with 0 <= I < N", "[sweep]") {
  CHECK(parse_shard("0/1").count == 1);
  CHECK(parse_shard("3/4").index == 3);
  for (const char* bad : {"4/4", "-1/4", "1/0", "1", "a/b", "1/4x", "/4"}) CHECK_THROWS_AS(parse_shard(bad), std::invalid_argument);
}

TEST_CASE("a grid key in the file expands like --grid, and --grid replaces its axis", "[sweep]") {
  otsimu::testing::TempDir dir("grid");
  const auto file = dir.path / "g.yaml";
  {
    std::ofstream f(file);
    f << "include: " << kSmall.string() << "\nvariants:\n  - label: only\ngrid:\n  occlusion.accumulate_s: [3, 4, 5]\n"
      << "  ots.rate_hz: [10, 20]\n";
  }
  const auto v = load_scenario(file);
  REQUIRE(v.size() == 6);
  CHECK(v[5].label == "only occlusion.accumulate_s=5 ots.rate_hz=20");
  CHECK(v[5].ots.rate_hz == 20.0);
  const auto w = load_scenario(file, {parse_grid_arg("ots.rate_hz=40")});
  REQUIRE(w.size() == 3);
  CHECK(w[0].ots.rate_hz == 40.0);
  {
    std::ofstream f(file);
    f << "include: " << kSmall.string() << "\ngrid:\n  occlusion.accumulate_s: [3, -4]\n";
  }
  CHECK_THROWS_WITH(load_scenario(file), Catch::Contains("g.yaml:3:") && Catch::Contains("occlusion.accumulate_s"));
}

TEST_CASE("a grid with a missing value or too many variants is refused before any variant is read", "[sweep]") {
  otsimu::testing::TempDir dir("grid");
  const auto file = dir.path / "g.yaml";
  {
    std::ofstream f(file);
    f << "include: " << kSmall.string() << "\ngrid: {occlusion.accumulate_s: [2, 3,, 4]}\n";
  }
  CHECK_THROWS_WITH(load_scenario(file), Catch::Contains("g.yaml:2:") && Catch::Contains("grid.occlusion.accumulate_s[2]") &&
                                             Catch::Contains("a value is missing"));
  // 2 file variants x 100 x 51 = 10 200 > 10 000; the count is checked before a variant is read
  // (so also before the bad value at the end is seen).
  {
    std::ofstream f(file);
    f << "include: " << kSmall.string() << "\ngrid:\n  occlusion.accumulate_s: [";
    for (int i = 0; i < 100; ++i) f << (i ? ", " : "") << 3 + i % 5;
    f << "]\n  ots.rate_hz: [";
    for (int i = 0; i < 50; ++i) f << 10 + i << ", ";
    f << "-1]\n";
  }
  CHECK_THROWS_WITH(load_scenario(file), Catch::Contains("g.yaml:3:") &&
                                             Catch::Contains("expands to more than 10000 variants (2 variant(s) x 100 x 51 values)"));
  // Under a cap the count passes, and the bad value is the error.
  CHECK_THROWS_WITH(load_scenario(file, {}, 20000), Catch::Contains("ots.rate_hz"));
  CHECK(load_scenario(kSmall, {parse_grid_arg("ots.rate_hz=10,20")}, 4).size() == 4);
  CHECK_THROWS_WITH(load_scenario(kSmall, {parse_grid_arg("ots.rate_hz=10,20,30")}, 4), Catch::Contains("more than 4"));
}
