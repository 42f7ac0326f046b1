// DSP throughput: every stage is read as a ratio to the bare-FFTW baseline of the same cube size
// (BM_BareFftw/<layout>/<cube>; the baseline is the fastest complete layout, see bare_fftw.hpp).
// Names: BM_<Stage>/<cube>. scripts/bench turns the JSON output into the ratio table.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

#include "bench_common.hpp"
#include "drn/detection/cfar.hpp"
#include "drn/detection/peaks.hpp"
#include "drn/dsp/angle_estimation.hpp"
#include "drn/dsp/range_doppler_processor.hpp"
#include "drn/dsp/tdm_mimo.hpp"

namespace {

using drn::bench::Cube;
using drn::bench::cube_samples;
using drn::bench::set_cube_counters;

// ---- baseline ----------------------------------------------------------------------------------

void BM_BareFftw(benchmark::State& state, drn::bench::BareLayout layout, Cube c) {
  const auto shape = drn::bench::radar(c).cube_shape();
  drn::bench::BareFftwRangeDoppler bare(shape.loops, shape.slots * shape.rx, shape.samples, layout);
  for (auto _ : state) {
    bare.run();
    benchmark::DoNotOptimize(bare.output());
  }
  set_cube_counters(state, bare.cube_samples());
}

// The bare Doppler transform alone, contiguous plan on transposed data (the faster Doppler layout).
void BM_BareDopplerFft(benchmark::State& state, Cube c) {
  const auto shape = drn::bench::radar(c).cube_shape();
  drn::bench::BareFftwRangeDoppler bare(shape.loops, shape.slots * shape.rx, shape.samples,
                                        drn::bench::BareLayout::kTransposedRange);
  bare.run_range();
  for (auto _ : state) {
    bare.run_doppler();
    benchmark::DoNotOptimize(bare.output());
  }
  set_cube_counters(state, bare.cube_samples());
}

// ---- range-Doppler stages ----------------------------------------------------------------------

std::unique_ptr<drn::RangeDopplerProcessor> make_rd(
    Cube c, bool clutter, drn::RangeDopplerConfig::Kernels kernels = drn::RangeDopplerConfig::Kernels::kFastest) {
  drn::RangeDopplerConfig rc = drn::RangeDopplerConfig::from_radar(drn::bench::radar(c));
  rc.clutter_removal = clutter;
  rc.kernels = kernels;
  rc.rigor = drn::FftPlanRigor::kMeasure;
  rc.wisdom_file = drn::bench::bench_wisdom_file();
  return drn::make_range_doppler_processor(rc);
}

// Range FFT: Hann window fused with the copy into the plan buffer, one batched FFT per loop.
void BM_RangeFft(benchmark::State& state, Cube c) {
  auto rd = make_rd(c, false);
  const drn::FrameCube& f = drn::bench::frame(c);
  for (auto _ : state) {
    rd->range_stage(f);
    benchmark::ClobberMemory();
  }
  set_cube_counters(state, cube_samples(c));
}

// Doppler stage as the chain runs it, fused: tile transpose + Doppler window (+ clutter removal)
// + Doppler FFT + |X|^2 summed over the virtual channels. Clutter removal's own cost is the
// difference BM_DopplerStageClutter - BM_DopplerStage.
void doppler_stage(benchmark::State& state, Cube c, bool clutter) {
  auto rd = make_rd(c, clutter);
  drn::RangeDopplerPower power;
  rd->range_stage(drn::bench::frame(c));
  rd->doppler_stage(power);
  for (auto _ : state) {
    rd->doppler_stage(power);
    benchmark::DoNotOptimize(power.power.data());
  }
  set_cube_counters(state, cube_samples(c));
}
void BM_DopplerStage(benchmark::State& state, Cube c) { doppler_stage(state, c, false); }
void BM_DopplerStageClutter(benchmark::State& state, Cube c) { doppler_stage(state, c, true); }

// Non-coherent integration as a separate pass over the complex cube (the chain fuses it into the
// Doppler stage; this is its stand-alone cost, for reference): power[r][d] = sum_v |X_v[r][d]|^2.
void BM_NonCoherentIntegration(benchmark::State& state, Cube c) {
  auto rd = make_rd(c, false);
  drn::RangeDopplerPower power;
  rd->run(drn::bench::frame(c), power);
  const drn::RangeDopplerCubeView v = rd->cube();
  const std::size_t cells = v.range_bins * v.doppler_bins;
  for (auto _ : state) {
    float* __restrict p = power.power.data();
    std::fill(p, p + cells, 0.0f);
    for (std::size_t ch = 0; ch < v.virtual_channels; ++ch) {
      const float* __restrict x = reinterpret_cast<const float*>(v.data + ch * v.channel_stride);
      for (std::size_t i = 0; i < cells; ++i) p[i] += x[2 * i] * x[2 * i] + x[2 * i + 1] * x[2 * i + 1];
    }
    benchmark::DoNotOptimize(p);
  }
  set_cube_counters(state, cube_samples(c));
}

// Range + Doppler stages (RangeDopplerProcessor::run), without and with clutter removal.
void range_doppler(benchmark::State& state, Cube c, bool clutter,
                   drn::RangeDopplerConfig::Kernels kernels = drn::RangeDopplerConfig::Kernels::kFastest) {
  auto rd = make_rd(c, clutter, kernels);
  drn::RangeDopplerPower power;
  const drn::FrameCube& f = drn::bench::frame(c);
  rd->run(f, power);
  for (auto _ : state) {
    rd->run(f, power);
    benchmark::DoNotOptimize(power.power.data());
  }
  set_cube_counters(state, cube_samples(c));
}
void BM_RangeDoppler(benchmark::State& state, Cube c) { range_doppler(state, c, false); }
void BM_RangeDopplerClutter(benchmark::State& state, Cube c) { range_doppler(state, c, true); }
// The same with the baseline-ISA copy/transpose/power kernels (RangeDopplerConfig::Kernels::kPortable):
// BM_RangeDopplerClutter / this is what the AVX-512 clones buy, read within one binary.
void BM_RangeDopplerClutterPortable(benchmark::State& state, Cube c) {
  range_doppler(state, c, true, drn::RangeDopplerConfig::Kernels::kPortable);
}

// ---- angle estimation ----------------------------------------------------------------------------

// Per detection: the virtual-channel snapshot of the cell, TDM compensation for its velocity and
// the azimuth FFT beamformer with Newton refinement + elevation. Items = detections.
void BM_AngleEstimation(benchmark::State& state, Cube c) {
  const drn::RadarConfig& radar = drn::bench::radar(c);
  auto rd = make_rd(c, false);
  drn::RangeDopplerPower power;
  rd->run(drn::bench::frame(c), power);
  const drn::VirtualArray array = drn::make_virtual_array(radar);
  drn::TdmCompensator tdm(radar, array);
  drn::AngleFftConfig ac;
  ac.fft_size = drn::bench::chain_options(c, false).angle.fft_size;
  drn::AngleFftEstimator angle(array, ac);
  std::vector<drn::cf32> snap(array.size()), comp(array.size());
  const drn::RangeDopplerCubeView view = rd->cube();
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t r = (i * 37) % view.range_bins, d = (i * 11) % view.doppler_bins;
    ++i;
    view.snapshot(r, d, snap);
    tdm.compensate(snap, 1.5, comp);
    benchmark::DoNotOptimize(angle.estimate(comp));
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * array.size() * sizeof(drn::cf32)));
}

// ---- whole frame -------------------------------------------------------------------------------

// FrameProcessor::process: range/Doppler stages, CA-CFAR, peak grouping, per-detection measurement
// (sub-bin interpolation, TDM, angle, variances) - what `drn process --threads 1` times per frame.
void frame(benchmark::State& state, Cube c, bool clutter) {
  drn::FrameProcessor proc(drn::bench::radar(c), drn::bench::chain_options(c, clutter));
  const drn::FrameCube& f = drn::bench::frame(c);
  std::vector<drn::Detection> dets;
  proc.process(f, dets);
  for (auto _ : state) {
    proc.process(f, dets);
    benchmark::DoNotOptimize(dets.data());
  }
  state.counters["detections"] = static_cast<double>(dets.size());
  set_cube_counters(state, cube_samples(c));
}
void BM_Frame(benchmark::State& state, Cube c) { frame(state, c, false); }
void BM_FrameClutter(benchmark::State& state, Cube c) { frame(state, c, true); }

// Multi-frame input: a batch of 16 (cascade: 4) different frames through ParallelFrameProcessor with 1 or 2
// worker threads (wall-clock time; items = cube samples of all frames, frames/s = items / samples).
void BM_FramesParallel(benchmark::State& state, Cube c) {
  const std::size_t threads = static_cast<std::size_t>(state.range(0));
  const std::size_t kFrames = c == Cube::kAwr1843 ? 16 : 4;
  std::vector<drn::FrameCube> frames;
  for (std::size_t i = 0; i < kFrames; ++i) frames.push_back(drn::bench::frame(c, i));
  drn::ParallelFrameProcessor proc(drn::bench::radar(c), drn::bench::chain_options(c, false), threads);
  std::vector<std::vector<drn::Detection>> out;
  proc.process(frames, out);
  for (auto _ : state) {
    proc.process(frames, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(kFrames), benchmark::Counter::kIsIterationInvariantRate);
  set_cube_counters(state, kFrames * cube_samples(c));
}

#define DRN_BENCH_BOTH(fn)                                                                     \
  BENCHMARK_CAPTURE(fn, awr1843, Cube::kAwr1843)->Unit(benchmark::kMicrosecond);              \
  BENCHMARK_CAPTURE(fn, cascade, Cube::kCascade)->Unit(benchmark::kMicrosecond)

using drn::bench::BareLayout;
BENCHMARK_CAPTURE(BM_BareFftw, strided_doppler/awr1843, BareLayout::kStridedDoppler, Cube::kAwr1843)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_BareFftw, transposed_range/awr1843, BareLayout::kTransposedRange, Cube::kAwr1843)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_BareFftw, fftw_2d/awr1843, BareLayout::kTwoDimensional, Cube::kAwr1843)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_BareFftw, fft_floor/awr1843, BareLayout::kFftFloor, Cube::kAwr1843)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_BareFftw, strided_doppler/cascade, BareLayout::kStridedDoppler, Cube::kCascade)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_BareFftw, transposed_range/cascade, BareLayout::kTransposedRange, Cube::kCascade)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_BareFftw, fftw_2d/cascade, BareLayout::kTwoDimensional, Cube::kCascade)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_BareFftw, fft_floor/cascade, BareLayout::kFftFloor, Cube::kCascade)
    ->Unit(benchmark::kMicrosecond);
DRN_BENCH_BOTH(BM_BareDopplerFft);
DRN_BENCH_BOTH(BM_RangeFft);
DRN_BENCH_BOTH(BM_DopplerStage);
DRN_BENCH_BOTH(BM_DopplerStageClutter);
DRN_BENCH_BOTH(BM_NonCoherentIntegration);
DRN_BENCH_BOTH(BM_RangeDoppler);
DRN_BENCH_BOTH(BM_RangeDopplerClutter);
BENCHMARK_CAPTURE(BM_RangeDopplerClutterPortable, awr1843, Cube::kAwr1843)->Unit(benchmark::kMicrosecond);
DRN_BENCH_BOTH(BM_AngleEstimation);
DRN_BENCH_BOTH(BM_Frame);
DRN_BENCH_BOTH(BM_FrameClutter);
BENCHMARK_CAPTURE(BM_FramesParallel, awr1843, Cube::kAwr1843)
    ->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FramesParallel, cascade, Cube::kCascade)
    ->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
