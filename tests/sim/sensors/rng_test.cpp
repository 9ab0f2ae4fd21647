#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/sensors/rng.hpp"

using otsimu::NormalStream;
using otsimu::Rng;

TEST_CASE("A stream is fixed by (seed, run, name) alone", "[rng]") {
  Rng a = Rng::for_stream(7, 3, "imu2");
  Rng b = Rng::for_stream(7, 3, "imu2");
  // Drawing from other streams in between changes nothing.
  Rng other = Rng::for_stream(7, 3, "ots");
  for (int i = 0; i < 100; ++i) (void)other.normal();
  for (int i = 0; i < 1000; ++i) REQUIRE(a() == b());

  // Any change of seed, run or name gives a different stream.
  const std::uint64_t first = Rng::for_stream(7, 3, "imu2")();
  CHECK(Rng::for_stream(8, 3, "imu2")() != first);
  CHECK(Rng::for_stream(7, 4, "imu2")() != first);
  CHECK(Rng::for_stream(7, 3, "imu1")() != first);
  // Swapped seed and run are unrelated streams.
  CHECK(Rng::for_stream(1, 2, "x")() != Rng::for_stream(2, 1, "x")());
}

TEST_CASE("Child streams ignore how far the parent has advanced, and reset replays", "[rng]") {
  Rng parent = Rng::for_stream(1, 0, "ots");
  const Rng c0 = parent.child("noise");
  for (int i = 0; i < 10; ++i) (void)parent();
  Rng c1 = parent.child("noise");
  Rng c0_copy = c0;
  for (int i = 0; i < 100; ++i) REQUIRE(c0_copy.normal() == c1.normal());
  CHECK(parent.child("timing")() != parent.child("noise")());

  Rng r = Rng::for_stream(5, 5, "s");
  std::vector<double> first;
  for (int i = 0; i < 11; ++i) first.push_back(r.normal());  // odd count leaves a spare normal
  r.reset();
  for (int i = 0; i < 11; ++i) REQUIRE(r.normal() == first[static_cast<std::size_t>(i)]);
}

TEST_CASE("Uniform and normal draws have the right moments", "[rng]") {
  Rng r = Rng::for_stream(2024, 0, "moments");
  const int n = 400'000;
  double su = 0, suu = 0, sn = 0, snn = 0, sn4 = 0;
  double umin = 1, umax = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    su += u;
    suu += u * u;
    umin = std::min(umin, u);
    umax = std::max(umax, u);
    const double z = r.normal();
    sn += z;
    snn += z * z;
    sn4 += z * z * z * z;
  }
  // Uniform on [0, 1): mean 1/2 (sd of the mean 0.289 / sqrt(n) = 4.6e-4), E[u^2] = 1/3.
  CHECK(std::abs(su / n - 0.5) < 5 * 4.6e-4);
  CHECK(std::abs(suu / n - 1.0 / 3.0) < 5 * 4.7e-4);
  CHECK(umin >= 0.0);
  CHECK(umax < 1.0);
  // Standard normal: mean 0 (sd 1/sqrt(n) = 1.6e-3), variance 1 (sd sqrt(2/n) = 2.2e-3),
  // fourth moment 3 (sd sqrt(96/n) = 0.0155).
  CHECK(std::abs(sn / n) < 5 * 1.6e-3);
  CHECK(std::abs(snn / n - 1.0) < 5 * 2.2e-3);
  CHECK(std::abs(sn4 / n - 3.0) < 5 * 0.0155);
}

TEST_CASE("A normal stream gives the generator's own normals in blocks", "[rng]") {
  // Across many blocks (a block is 32 normals) and a rejection now and then (21 % of points).
  Rng one_by_one = Rng::for_stream(3, 1, "imu2").child("gyro_noise");
  NormalStream blocks(Rng::for_stream(3, 1, "imu2").child("gyro_noise"));
  for (int i = 0; i < 10'000; ++i) REQUIRE(blocks.normal() == one_by_one.normal());
  // A copy carries on from where the original was, block and all.
  NormalStream copy = blocks;
  for (int i = 0; i < 45; ++i) REQUIRE(copy.normal() == blocks.normal());
  // Another stream, another sequence.
  NormalStream other(Rng::for_stream(3, 1, "imu2").child("accel_noise"));
  NormalStream same(Rng::for_stream(3, 1, "imu2").child("gyro_noise"));
  CHECK(other.normal() != same.normal());
}
