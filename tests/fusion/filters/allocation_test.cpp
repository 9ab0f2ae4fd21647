// Proves the filters do not touch the heap per step: this file replaces the global operator new
// of the test executable and counts calls while a steady-state loop of predict/update runs.
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>
#include <vector>

#include "fusion/filters/filters.hpp"
#include "synthetic_stream.hpp"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};

void* counted_alloc(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* counted_aligned_alloc(std::size_t n, std::size_t align) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t size = (n + align - 1) / align * align;
  if (void* p = std::aligned_alloc(align, size == 0 ? align : size)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void* operator new(std::size_t n, std::align_val_t a) { return counted_aligned_alloc(n, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t n, std::align_val_t a) {
  return counted_aligned_alloc(n, static_cast<std::size_t>(a));
}
// The nothrow forms too, so that every allocation and deallocation goes through malloc/free
// (with only some replaced, AddressSanitizer reports an alloc-dealloc mismatch).
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return counted_alloc(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return counted_alloc(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  try {
    return counted_aligned_alloc(n, static_cast<std::size_t>(a));
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  try {
    return counted_aligned_alloc(n, static_cast<std::size_t>(a));
  } catch (...) {
    return nullptr;
  }
}
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

using namespace otsimu;
using namespace otsimu::testing;

TEST_CASE("No heap allocation per predict/update step", "[filters][allocation]") {
  // Every code path of a run: latency (re-propagation, pending frames), occlusion with tilt
  // updates, an outlier (gate), duplicates and out-of-order samples, estimate() calls.
  SyntheticOptions o;
  o.duration_s = 30.0;
  o.ots_latency_ns = 30'000'000;
  o.occlusions = {{12.0, 18.0}};
  o.outliers = {{22.0, Vec3(0.1, 0.0, 0.0)}};
  std::vector<Event> events;
  generate(o, [&](const Event& e) { events.push_back(e); });
  // Frames that arrive before the IMU of their instant (IMU late by 20 ms): the pending queue.
  SyntheticOptions early = o;
  early.ots_latency_ns = 0;
  early.imu1_first = false;
  std::vector<Event> early_events;
  generate(early, [&](const Event& e) { early_events.push_back(e); });
  // Move each frame ahead of the two IMU samples of its instant.
  for (std::size_t k = 2; k < early_events.size(); ++k) {
    if (!early_events[k].is_imu && early_events[k - 1].is_imu && early_events[k - 2].is_imu &&
        early_events[k - 1].imu.t_ns == early_events[k].ots.t_ns)
      std::rotate(early_events.begin() + static_cast<std::ptrdiff_t>(k - 2),
                  early_events.begin() + static_cast<std::ptrdiff_t>(k),
                  early_events.begin() + static_cast<std::ptrdiff_t>(k + 1));
  }

  FilterConfig cfg = matching_config(o);
  FilterConfig cfg_scale = cfg;
  cfg_scale.eskf.estimate_gyro_scale = true;
  // A real rig's options: mounting states, robust and adaptive OTS updates, rate-dependent noise.
  FilterConfig cfg_rig = cfg_scale;
  cfg_rig.eskf.estimate_gyro_misalignment = true;
  cfg_rig.eskf.robust_probability = 0.99;
  cfg_rig.eskf.adaptive_ots_noise = true;
  cfg_rig.noise.gyroscope_noise_per_rad_s = 1e-3;
  cfg_rig.noise.ots_orientation_sigma_per_rad_s = 1e-3;
  struct Case {
    const char* name;
    const FilterConfig* cfg;
    const std::vector<Event>* events;
  };
  for (const Case& c : {Case{"eskf", &cfg, &events}, Case{"eskf", &cfg_scale, &events}, Case{"eskf", &cfg_rig, &events},
                        Case{"eskf", &cfg, &early_events},
                        Case{"paper", &cfg, &events}, Case{"gyro", &cfg, &events}}) {
    const std::unique_ptr<Filter> f = make_filter(c.name, *c.cfg, calibration_for(o));
    const std::size_t warmup = 1000;
    for (std::size_t i = 0; i < warmup; ++i) feed(*f, (*c.events)[i]);
    g_allocations = 0;
    g_counting = true;
    double sink = 0.0;
    for (std::size_t i = warmup; i < c.events->size(); ++i) {
      const Event& e = (*c.events)[i];
      feed(*f, e);
      if (i % 50 == 0) feed(*f, e);                    // duplicate
      if (i % 77 == 0) feed(*f, (*c.events)[i - 40]);  // out of order
      sink += f->estimate().q_OM.w();
    }
    g_counting = false;
    INFO(c.name << (c.cfg == &cfg_scale ? " (scale)" : "") << (c.cfg == &cfg_rig ? " (real rig)" : "")
                << (c.events == &early_events ? " (early OTS)" : ""));
    CHECK(g_allocations.load() == 0);
    CHECK(f->diagnostics().ots_accepted > 400);
    CHECK(std::isfinite(sink));
    if (c.cfg == &cfg && c.events == &events && std::string_view(c.name) == "eskf") {
      CHECK(f->diagnostics().tilt_updates > 5);
      CHECK(f->diagnostics().ots_gated >= 1);
    }
  }
}
