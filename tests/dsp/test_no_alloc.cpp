// No heap allocation while a frame is processed: a counting global operator new (all forms) and,
// to see allocations made inside FFTW (which uses malloc/posix_memalign, not operator new), counting
// wrappers of the C allocator entry points that forward to glibc's __libc_* functions.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "drn/dsp/angle_estimation.hpp"
#include "drn/dsp/peak_interpolation.hpp"
#include "drn/dsp/range_doppler_processor.hpp"
#include "drn/dsp/tdm_mimo.hpp"
#include "dsp_test_util.hpp"

namespace {
std::atomic<long> g_news{0};
std::atomic<long> g_mallocs{0};
std::atomic<bool> g_counting{false};
}  // namespace

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) {
  if (g_counting.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
int posix_memalign(void** out, std::size_t align, std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
  void* p = __libc_memalign(align, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
void* aligned_alloc(std::size_t align, std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(align, n);
}
void* memalign(std::size_t align, std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(align, n);
}
void free(void* p) { __libc_free(p); }
}

void* operator new(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_news.fetch_add(1, std::memory_order_relaxed);
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return ::operator new(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  if (g_counting.load(std::memory_order_relaxed)) g_news.fetch_add(1, std::memory_order_relaxed);
  const std::size_t al = std::max(static_cast<std::size_t>(a), sizeof(void*));
  if (void* p = __libc_memalign(al, n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) { return ::operator new(n, a); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }

namespace {

using drn::cf32;

struct Counter {
  Counter() {
    g_news = 0;
    g_mallocs = 0;
    g_counting = true;
  }
  ~Counter() { g_counting = false; }
};

TEST(NoAllocation, CounterSeesAllocations) {
  // The instrument itself works: a vector and a malloc are counted.
  long news = 0, mallocs = 0;
  {
    Counter c;
    std::vector<int> v(100);
    void* p = std::malloc(10);
    news = g_news;
    mallocs = g_mallocs;
    std::free(p);
  }
  EXPECT_GE(news, 1);
  EXPECT_GE(mallocs, 1);
}

TEST(NoAllocation, FrameProcessingAllocatesNothing) {
  // AWR1843-class frame shape (smaller loop count to keep the test fast), complex and real ADC,
  // with clutter removal and zero padding, MEASURE plans (the production setting).
  for (bool complex_adc : {true, false}) {
    const auto radar = drn::test::small_radar({1, 4, 2}, 32, 128);
    auto cfg = drn::RangeDopplerConfig::from_radar(radar);
    cfg.complex_adc = complex_adc;
    cfg.clutter_removal = true;
    cfg.range_fft_size = 256;
    cfg.doppler_fft_size = 64;
    cfg.rigor = drn::FftPlanRigor::kMeasure;
    auto proc = drn::make_range_doppler_processor(cfg);
    const auto array = drn::make_virtual_array(radar);
    drn::TdmCompensator tdm(radar, array);
    drn::AngleFftEstimator angle(array);
    drn::CaponConfig ccfg;
    ccfg.subarray_size = 6;
    drn::CaponEstimator capon(array, ccfg);
    const auto wd = drn::make_window(cfg.doppler_window, 32);
    drn::PeakInterpolator interp(wd, 64);
    drn::FrameCube frame(cfg.shape);
    drn::test::fill_noise(frame, 1, 5.0);
    drn::test::add_scatterer(frame, radar, 10.0, 20.0, 2.0, 0.3, 0.1);
    drn::RangeDopplerPower power;
    std::vector<cf32> snap(array.size()), comp(array.size());
    drn::MusicEstimator music(array, drn::MusicConfig{ccfg.scan_points, true, 6});
    std::vector<float> cap(ccfg.scan_points);
    double peaks[4];
    proc->run(frame, power);  // first call sizes `power`
    long news = 0, mallocs = 0;
    {
      Counter c;
      for (int rep = 0; rep < 3; ++rep) {
        proc->run(frame, power);
        proc->cube().snapshot(10, 33, snap);
        const double off = interp.offset_from_powers(power.at(10, 32), power.at(10, 33), power.at(10, 34));
        const auto h = tdm.resolve(snap, off * 0.1, comp);
        const auto a = angle.estimate(comp);
        capon.spectrum(comp, 1, cap);
        capon.find_peaks(cap, peaks);
        music.spectrum(comp, 1, 2, cap);
        (void)h;
        (void)a;
      }
      news = g_news;
      mallocs = g_mallocs;
    }
    EXPECT_EQ(news, 0) << (complex_adc ? "complex" : "real") << " ADC";
    EXPECT_EQ(mallocs, 0) << (complex_adc ? "complex" : "real") << " ADC";
  }
}

}  // namespace
