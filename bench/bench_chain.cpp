// DSP throughput: every stage is read as a ratio to BM_BareFftw of the same cube size.
#include <benchmark/benchmark.h>

#include "bare_fftw.hpp"

namespace {

struct CubeSize {
  const char* name;
  std::size_t loops, channels, samples;
};
// AWR1843-class frame (3 TX x 4 RX) and a 4-chip cascade frame (12 TX x 16 RX).
constexpr CubeSize kAwr1843{"awr1843", 128, 12, 256};
constexpr CubeSize kCascade{"cascade", 128, 192, 256};

void set_counters(benchmark::State& state, std::size_t samples) {
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(samples));
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(samples) * 8);
}

void BM_BareFftw(benchmark::State& state, CubeSize size) {
  drn::bench::BareFftwRangeDoppler bare(size.loops, size.channels, size.samples);
  for (auto _ : state) {
    bare.run();
    benchmark::DoNotOptimize(bare.output());
  }
  set_counters(state, bare.cube_samples());
}
BENCHMARK_CAPTURE(BM_BareFftw, awr1843, kAwr1843)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_BareFftw, cascade, kCascade)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
