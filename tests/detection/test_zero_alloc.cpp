// FrameProcessor::process allocates nothing after warm-up. Every heap allocation of the process
// (operator new, FFTW's fftwf_malloc, C code) goes through malloc & co., which this test binary
// interposes with counting versions that forward to glibc's implementations.
#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>
#include <cstdlib>

#include "detection_test_util.hpp"
#include "drn/detection/frame_processor.hpp"

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

static std::atomic<long> g_allocations{0};
static std::atomic<bool> g_counting{false};
static void count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
void* malloc(std::size_t n) { count(); return __libc_malloc(n); }
void* calloc(std::size_t a, std::size_t b) { count(); return __libc_calloc(a, b); }
void* realloc(void* p, std::size_t n) { count(); return __libc_realloc(p, n); }
void* aligned_alloc(std::size_t al, std::size_t n) { count(); return __libc_memalign(al, n); }
void* memalign(std::size_t al, std::size_t n) { count(); return __libc_memalign(al, n); }
int posix_memalign(void** out, std::size_t al, std::size_t n) {
  count();
  *out = __libc_memalign(al, n);
  return *out ? 0 : 12;  // ENOMEM
}
}

namespace drn {
namespace {

TEST(ZeroAllocation, CountingMallocSeesAllocations) {
  // the counter works: a vector allocation is seen
  g_allocations = 0;
  g_counting = true;
  auto* v = new std::vector<int>(100);
  g_counting = false;
  delete v;
  EXPECT_GE(g_allocations.load(), 2);
}

TEST(ZeroAllocation, ProcessAllocatesNothingAfterWarmUp) {
  for (auto kind : {CfarKind::kCellAveraging, CfarKind::kGreatestOf, CfarKind::kSmallestOf, CfarKind::kOrderStatistic}) {
    const RadarConfig radar = test::small_radar(128, 64, {0, 2, 1});
    ChirpTrainSynthesizer synth(radar);
    std::vector<test::PointTarget> targets = {{40, 1.5, 0.3, 0.1, 0}, {90, -2.0, -0.2, 0.0, 0}, {20, 0.0, 0.0, 0.0, 0}};
    for (auto& t : targets) t.rcs_m2 = test::rcs_for_snr(synth, t.range_m, -10.0);
    const Scene scene = test::point_scene(radar, targets);
    std::vector<FrameCube> frames(4);
    for (std::size_t i = 0; i < frames.size(); ++i) synth.synthesize_frame(scene, i, 1, frames[i]);
    ProcessingOptions opt;
    opt.rigor = FftPlanRigor::kEstimate;
    opt.cfar.kind = kind;
    opt.cfar.pfa = 1e-3;  // plenty of hits, so peak grouping and measurement run many times
    FrameProcessor proc(radar, opt);
    std::vector<Detection> out;
    proc.process(frames[0], out);  // warm-up: sizes the caller's vector
    g_allocations = 0;
    g_counting = true;
    std::size_t total = 0;
    for (int rep = 0; rep < 3; ++rep) {
      for (const auto& f : frames) {
        proc.process(f, out);
        total += out.size();
      }
    }
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0) << to_string(kind);
    EXPECT_GE(total, 12 * 3u);
  }
}

}  // namespace
}  // namespace drn
