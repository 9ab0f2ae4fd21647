// Monte Carlo throughput of the harness (issue 5's target: 1000 runs of a 30 s scenario with the
// three filters in <= 10 s on 2 threads, and >= 1.8x from 1 to 2 threads). The truth is simulated
// once outside the timed loop, as the runner does per variant; calibration comes from the truth so
// that the figure measures sensors + filters + metrics.
#include <benchmark/benchmark.h>

#include "bench/eval/runner.hpp"
#include "bench/scenario/scenario.hpp"

using namespace otsimu::bench;

namespace {

const Scenario& scenario() {
  static const Scenario s = [] {
    auto v = load_scenario(std::string(OTSIMU_SOURCE_DIR) + "/scenarios/paper/table5.yaml");
    Scenario x = v[1];  // 4 s period: 5 s rest + 10 s visible + 10 s occluded; extend to 30 s
    x.occlusion.window_s = 15.0;
    x.calibration.source = CalibrationSpec::Source::kTruth;
    return x;
  }();
  return s;
}

const VariantSetup& setup() {
  static const VariantSetup v = prepare_variant(scenario());
  return v;
}

void BM_MonteCarlo(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const int runs = static_cast<int>(state.range(1));
  setup();
  for (auto _ : state) {
    MonteCarloOptions o;
    o.runs = runs;
    o.threads = threads;
    const MonteCarloResult r = run_monte_carlo(scenario(), setup(), o);
    benchmark::DoNotOptimize(r.runs.data());
  }
  state.counters["runs_per_s"] = benchmark::Counter(static_cast<double>(runs) * static_cast<double>(state.iterations()),
                                                    benchmark::Counter::kIsRate);
}
// The figure: 1000 runs, on 1 and on 2 threads.
BENCHMARK(BM_MonteCarlo)->Args({1, 1000})->Args({2, 1000})->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
