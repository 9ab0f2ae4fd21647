#pragma once
// Seeded random streams (docs/DESIGN.md section 4): one root seed per scenario; every stream gets its
// own generator derived by hashing (root seed, run index, stream name), so a stream's numbers do
// not depend on which other streams exist, in which order they were drawn, or on the thread count.
//
//   Rng imu2 = Rng::for_stream(seed, run, "imu2");   // one sensor
//   Rng fle = imu2.child("fle");                      // a sub-stream of it, keyed by name
//
// Generator: xoshiro256++ (Blackman & Vigna 2019), state seeded from the 64-bit stream key by
// splitmix64, as its authors recommend. Names hash with FNV-1a (64 bit). Normal draws use
// Marsaglia's polar method, implemented here so that results are bit-identical across standard
// libraries (std::normal_distribution is implementation-defined).
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string_view>

namespace otsimu {

// splitmix64 finaliser: a bijective 64-bit mix with good avalanche.
constexpr std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// FNV-1a, 64 bit.
constexpr std::uint64_t fnv1a64(std::string_view s) {
  std::uint64_t h = 0xCBF29CE484222325ULL;
  for (const char c : s) {
    h ^= static_cast<std::uint8_t>(c);
    h *= 0x100000001B3ULL;
  }
  return h;
}

// The key of a named stream of one Monte Carlo run. Every input goes through its own mix before
// they are combined, so (seed, run) pairs such as (1, 2) and (2, 1) give unrelated keys.
constexpr std::uint64_t stream_key(std::uint64_t root_seed, std::uint64_t run_index,
                                   std::string_view stream_name) {
  std::uint64_t k = mix64(root_seed + 0x9E3779B97F4A7C15ULL);
  k = mix64(k ^ mix64(run_index + 0xD1B54A32D192ED03ULL));
  return mix64(k ^ fnv1a64(stream_name));
}

// xoshiro256++ with helpers for uniform and standard normal draws. Satisfies the C++
// UniformRandomBitGenerator requirements. Copying a generator copies its state.
class Rng {
 public:
  using result_type = std::uint64_t;

  explicit constexpr Rng(std::uint64_t key = 0) : key_(key) { reset(); }

  static constexpr Rng for_stream(std::uint64_t root_seed, std::uint64_t run_index,
                                  std::string_view stream_name) {
    return Rng(stream_key(root_seed, run_index, stream_name));
  }

  // An independent sub-stream keyed by this generator's key and `name`; it ignores how far
  // this generator has advanced.
  constexpr Rng child(std::string_view name) const {
    return Rng(mix64(key_ ^ mix64(fnv1a64(name) + 0x632BE59BD9B4E019ULL)));
  }

  constexpr std::uint64_t key() const { return key_; }

  // Back to the first draw of this stream.
  constexpr void reset() {
    std::uint64_t sm = key_;
    for (auto& word : s_) {
      sm += 0x9E3779B97F4A7C15ULL;
      word = mix64(sm);
    }
    has_spare_ = false;
    spare_ = 0.0;
  }

  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return std::numeric_limits<result_type>::max(); }

  constexpr result_type operator()() { return next_u64(); }

  constexpr std::uint64_t next_u64() {
    const std::uint64_t result = rotl(s_[0] + s_[3], 23) + s_[0];
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // Uniform on [0, 1) with 53 random bits.
  constexpr double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }

  // Standard normal N(0, 1) (Marsaglia polar method; the second value of each pair is kept).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u, v;
    const double s = polar_point(u, v);
    const double f = polar_scale(std::log(s), s);
    spare_ = v * f;
    has_spare_ = true;
    return u * f;
  }

  // The polar method in two halves, for NormalStream: a point (u, v) uniform in the unit disc
  // (without its centre), returning s = u^2 + v^2; the pair is (u, v) * polar_scale(log(s), s).
  double polar_point(double& u, double& v) {
    double s;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    return s;
  }
  static double polar_scale(double log_s, double s) { return std::sqrt(-2.0 * log_s / s); }

  // True with probability p (p <= 0 never, p >= 1 always); always consumes one draw.
  constexpr bool bernoulli(double p) { return uniform() < p; }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

  std::uint64_t key_ = 0;
  std::uint64_t s_[4] = {0, 0, 0, 0};
  bool has_spare_ = false;
  double spare_ = 0.0;
};

// The standard normals of a stream that draws nothing else (an IMU's noise and bias streams:
// 18 normals per reading), a block ahead: the same values in the same order as Rng::normal() on
// a copy of the same generator, given one with no spare normal pending (a fresh or reset one, as
// the IMU model passes: the spare is not carried over). One by one, each pair waits on its own logarithm, division and
// square root; a block's run in one loop, where they overlap.
class NormalStream {
 public:
  explicit NormalStream(const Rng& rng = Rng()) : rng_(rng) {}

  double normal() {
    if (next_ == kBlock) refill();
    return block_[static_cast<std::size_t>(next_++)];
  }

 private:
  static constexpr int kPairs = 16, kBlock = 2 * kPairs;

  void refill() {
    double u[kPairs], v[kPairs], s[kPairs], f[kPairs];
    for (int i = 0; i < kPairs; ++i) s[i] = rng_.polar_point(u[i], v[i]);
    for (int i = 0; i < kPairs; ++i) f[i] = Rng::polar_scale(std::log(s[i]), s[i]);
    for (int i = 0; i < kPairs; ++i) {
      block_[static_cast<std::size_t>(2 * i)] = u[i] * f[i];
      block_[static_cast<std::size_t>(2 * i + 1)] = v[i] * f[i];
    }
    next_ = 0;
  }

  Rng rng_;
  int next_ = kBlock;
  std::array<double, kBlock> block_{};
};

}  // namespace otsimu
