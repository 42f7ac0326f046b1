// Chirp-train synthesizer: one frame of the default scene (4 targets, 7 scatterers, thermal noise,
// 16-bit quantisation, range migration), read as a ratio to BM_Frame/awr1843 (bench_chain.cpp: the
// whole processing of the same cube) of the same run (issue 2: "well under the time it takes to
// process it"; our bar: <= 0.5x).
//  BM_Synthesize/<cube>            default scene as in scenes/default.json
//  BM_SynthesizePortable/<cube>    default scene, baseline-ISA kernels (kPortable)
//  BM_SynthesizeAvx2/<cube>        default scene, AVX2 clone (kAvx2; the default picks AVX-512 if present)
//  BM_SynthesizeNoiseOnly/<cube>   the same with no targets: the noise + quantisation floor
//  BM_SynthesizeTonesOnly/<cube>   the default scene without thermal noise: tone setup + recurrences
//  BM_SynthesizePhaseNoise/<cube>  the default scene with LO phase noise on
#include <benchmark/benchmark.h>

#include "bench_common.hpp"

namespace {

using drn::bench::Cube;

void synth(benchmark::State& state, Cube c, const drn::Scene& scene,
           drn::ChirpTrainSynthesizer::KernelChoice kernels = drn::ChirpTrainSynthesizer::KernelChoice::kFastest) {
  drn::ChirpTrainSynthesizer s(drn::bench::radar(c), kernels);
  drn::FrameCube out;
  std::size_t frame = 0;
  s.synthesize_frame(scene, frame, 7, out);
  for (auto _ : state) {
    s.synthesize_frame(scene, ++frame, 7, out);
    benchmark::DoNotOptimize(out.data());
  }
  drn::bench::set_cube_counters(state, drn::bench::cube_samples(c));
}

void BM_Synthesize(benchmark::State& state, Cube c) { synth(state, c, drn::bench::default_scene()); }

// The same with the baseline-ISA kernels (SSE2 on x86-64), to read what the AVX-512/AVX2 clones buy.
void BM_SynthesizePortable(benchmark::State& state, Cube c) {
  synth(state, c, drn::bench::default_scene(), drn::ChirpTrainSynthesizer::KernelChoice::kPortable);
}

void BM_SynthesizeAvx2(benchmark::State& state, Cube c) {
  synth(state, c, drn::bench::default_scene(), drn::ChirpTrainSynthesizer::KernelChoice::kAvx2);
}

void BM_SynthesizeNoiseOnly(benchmark::State& state, Cube c) {
  drn::Scene scene = drn::bench::default_scene();
  scene.targets.clear();
  synth(state, c, scene);
}

void BM_SynthesizeTonesOnly(benchmark::State& state, Cube c) {
  drn::Scene scene = drn::bench::default_scene();
  scene.options.noise = false;
  synth(state, c, scene);
}

void BM_SynthesizePhaseNoise(benchmark::State& state, Cube c) {
  drn::Scene scene = drn::bench::default_scene();
  scene.options.phase_noise = true;
  synth(state, c, scene);
}

BENCHMARK_CAPTURE(BM_Synthesize, awr1843, Cube::kAwr1843)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Synthesize, cascade, Cube::kCascade)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_SynthesizePortable, awr1843, Cube::kAwr1843)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_SynthesizeAvx2, awr1843, Cube::kAwr1843)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_SynthesizeNoiseOnly, awr1843, Cube::kAwr1843)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_SynthesizeNoiseOnly, cascade, Cube::kCascade)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_SynthesizeTonesOnly, awr1843, Cube::kAwr1843)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_SynthesizePhaseNoise, awr1843, Cube::kAwr1843)->Unit(benchmark::kMicrosecond);

}  // namespace
