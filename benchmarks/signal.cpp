// Per-sample cost of the filters of signal/filters.hpp (issue 4), per sample type.
//
// Names: BM_<Filter>/<sample type>, e.g. BM_RunningAverage10/Wrench. Every iteration pushes the
// next of 1024 precomputed random samples (uniform in [-10, 10] per component); the output goes
// through benchmark::DoNotOptimize; nothing allocates inside the timing loop.
//
// Run: forcesense_bench_signal --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <array>
#include <cstddef>
#include <cstdint>
#include <random>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include <forcesense/core/spatial.hpp>
#include <forcesense/signal/filters.hpp>

#include <benchmark/benchmark.h>

namespace {
using forcesense::Vector6;
using forcesense::Wrench;

template <class T>
std::vector<T> make_samples() {
  std::mt19937 rng(20261212);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  std::vector<T> samples(1024);
  for (T& s : samples) {
    if constexpr (std::is_same_v<T, double>) {
      s = u(rng);
    } else if constexpr (std::is_same_v<T, Wrench>) {
      s = Wrench{forcesense::Vector3(u(rng), u(rng), u(rng)),
                 forcesense::Vector3(u(rng), u(rng), u(rng))};
    } else {
      for (Eigen::Index k = 0; k < s.size(); ++k) {
        s(k) = u(rng);
      }
    }
  }
  return samples;
}

template <class Filter, class T>
void run(benchmark::State& state, Filter& filter) {
  const std::vector<T> samples = make_samples<T>();
  std::size_t k = 0;
  for (auto _ : state) {
    auto out = filter.push(samples[k]);
    benchmark::DoNotOptimize(out);
    k = (k + 1) & 1023u;
  }
  state.SetItemsProcessed(state.iterations());
}

template <class T>
void bm_block_average10(benchmark::State& state) {
  forcesense::BlockAverage<T, 10> f;
  run<decltype(f), T>(state, f);
}

template <class T>
void bm_running_average10(benchmark::State& state) {
  forcesense::RunningAverage<T, 10> f;
  run<decltype(f), T>(state, f);
}

template <class T>
void bm_low_pass(benchmark::State& state) {
  auto f = *forcesense::LowPass<T>::from_time_constant(0.05, 0.001);
  run<decltype(f), T>(state, f);
}

template <class T>
void bm_spike_guard5(benchmark::State& state) {
  forcesense::SpikeGuard<T, 5> f;
  run<decltype(f), T>(state, f);
}

void bm_stale_guard(benchmark::State& state) {
  forcesense::StaleGuard g = *forcesense::StaleGuard::make({0, 0.01});
  std::uint32_t seq = 0;
  double t = 0.0;
  for (auto _ : state) {
    auto c = g.check(++seq, t += 0.001);
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(state.iterations());
}
}  // namespace

BENCHMARK(bm_block_average10<double>)->Name("BM_BlockAverage10/double");
BENCHMARK(bm_block_average10<Vector6>)->Name("BM_BlockAverage10/Vector6");
BENCHMARK(bm_block_average10<Wrench>)->Name("BM_BlockAverage10/Wrench");
BENCHMARK(bm_running_average10<double>)->Name("BM_RunningAverage10/double");
BENCHMARK(bm_running_average10<Vector6>)->Name("BM_RunningAverage10/Vector6");
BENCHMARK(bm_running_average10<Wrench>)->Name("BM_RunningAverage10/Wrench");
BENCHMARK(bm_low_pass<double>)->Name("BM_LowPass/double");
BENCHMARK(bm_low_pass<Vector6>)->Name("BM_LowPass/Vector6");
BENCHMARK(bm_low_pass<Wrench>)->Name("BM_LowPass/Wrench");
BENCHMARK(bm_spike_guard5<double>)->Name("BM_SpikeGuard5/double");
BENCHMARK(bm_spike_guard5<Vector6>)->Name("BM_SpikeGuard5/Vector6");
BENCHMARK(bm_spike_guard5<Wrench>)->Name("BM_SpikeGuard5/Wrench");
BENCHMARK(bm_stale_guard)->Name("BM_StaleGuard");

BENCHMARK_MAIN();
