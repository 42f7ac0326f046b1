// CFAR per kind on the power map of a synthesized frame, and the training-window sweep.
//  BM_Cfar/<kind>/<cube>: guard 2x2, training 8 (range) x 4 (Doppler), Pfa 1e-5, K = virtual channels.
//  BM_CfarSweep/<kind>/train:T: AWR1843 map, guard 2x2, training T x T cells each side
//    (T = 1, 2, 4, 8, 16, 24): the outer window grows from 7x7 to 53x53 cells (24 to 2784 training
//    cells, counter train_cells). No kind's cost per cell has a term in the window size: CA/GO/SO
//    use running sums, OS rank histograms slid by column histograms (see cfar.hpp), so the time
//    must stay flat along the sweep; read it as the ratio train:24 / train:1 of the same kind.
//  BM_CfarSweepDoppler/os/train:T: OS with the range training fixed at 8 and the Doppler training
//    swept, which is the axis the window slides along.
#include <benchmark/benchmark.h>

#include <vector>

#include "bench_common.hpp"
#include "drn/detection/cfar.hpp"
#include "drn/dsp/range_doppler_processor.hpp"

namespace {

using drn::bench::Cube;

const drn::RangeDopplerPower& power_map(Cube c) {
  static std::map<int, drn::RangeDopplerPower> maps;
  auto it = maps.find(static_cast<int>(c));
  if (it == maps.end()) {
    drn::RangeDopplerConfig rc = drn::RangeDopplerConfig::from_radar(drn::bench::radar(c));
    rc.rigor = drn::FftPlanRigor::kEstimate;  // the map, not the FFT time, matters here
    auto rd = drn::make_range_doppler_processor(rc);
    drn::RangeDopplerPower p;
    rd->run(drn::bench::frame(c), p);
    it = maps.emplace(static_cast<int>(c), std::move(p)).first;
  }
  return it->second;
}

void run_cfar(benchmark::State& state, Cube c, drn::CfarParams params) {
  const drn::RangeDopplerPower& map = power_map(c);
  const auto shape = drn::bench::radar(c).cube_shape();
  params.integrated_channels = static_cast<int>(shape.slots * shape.rx);
  drn::CfarDetector cfar(params, map.range_bins, map.doppler_bins);
  std::vector<drn::CfarHit> hits;
  cfar.detect(map, hits);
  for (auto _ : state) {
    cfar.detect(map, hits);
    benchmark::DoNotOptimize(hits.data());
  }
  const std::int64_t cells = static_cast<std::int64_t>(map.range_bins * map.doppler_bins);
  state.counters["hits"] = static_cast<double>(hits.size());
  state.counters["train_cells"] = cfar.training_cells(map.range_bins / 2);  // an interior row
  state.SetItemsProcessed(state.iterations() * cells);
  state.SetBytesProcessed(state.iterations() * cells * static_cast<std::int64_t>(sizeof(float)));
}

void BM_Cfar(benchmark::State& state, drn::CfarKind kind, Cube c) {
  drn::CfarParams p;
  p.kind = kind;
  run_cfar(state, c, p);
}

// The same with the baseline-ISA row kernels (CfarParams::Kernels::kPortable): BM_Cfar / this is what
// the AVX-512 copy buys, read within one binary.
void BM_CfarPortable(benchmark::State& state, drn::CfarKind kind, Cube c) {
  drn::CfarParams p;
  p.kind = kind;
  p.kernels = drn::CfarParams::Kernels::kPortable;
  run_cfar(state, c, p);
}

void BM_CfarSweep(benchmark::State& state, drn::CfarKind kind) {
  drn::CfarParams p;
  p.kind = kind;
  p.train_range = p.train_doppler = static_cast<int>(state.range(0));
  run_cfar(state, Cube::kAwr1843, p);
}

void BM_CfarSweepDoppler(benchmark::State& state, drn::CfarKind kind) {
  drn::CfarParams p;
  p.kind = kind;
  p.train_range = 8;
  p.train_doppler = static_cast<int>(state.range(0));
  run_cfar(state, Cube::kAwr1843, p);
}

using K = drn::CfarKind;
#define DRN_CFAR_KIND(name, kind)                                                                     \
  BENCHMARK_CAPTURE(BM_Cfar, name/awr1843, kind, Cube::kAwr1843)->Unit(benchmark::kMicrosecond);      \
  BENCHMARK_CAPTURE(BM_Cfar, name/cascade, kind, Cube::kCascade)->Unit(benchmark::kMicrosecond);      \
  BENCHMARK_CAPTURE(BM_CfarSweep, name, kind)                                                         \
      ->ArgName("train")->Arg(1)->Arg(2)->Arg(4)->Arg(8)->Arg(16)->Arg(24)->Unit(benchmark::kMicrosecond)
DRN_CFAR_KIND(ca, K::kCellAveraging);
DRN_CFAR_KIND(go, K::kGreatestOf);
DRN_CFAR_KIND(so, K::kSmallestOf);
DRN_CFAR_KIND(os, K::kOrderStatistic);
BENCHMARK_CAPTURE(BM_CfarPortable, ca/awr1843, K::kCellAveraging, Cube::kAwr1843)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_CfarSweepDoppler, os, K::kOrderStatistic)
    ->ArgName("train")->Arg(1)->Arg(2)->Arg(4)->Arg(8)->Arg(16)->Arg(24)->Unit(benchmark::kMicrosecond);

}  // namespace
