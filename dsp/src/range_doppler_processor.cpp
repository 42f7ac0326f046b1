// FFTW implementation of RangeDopplerProcessor; see range_doppler_processor.hpp.
//
// Data flow of one frame (V = slots*rx virtual channels, L loops, Nr/Nd FFT sizes, R range bins),
// one virtual channel at a time, so that the channel's range spectra (L x R, ~270 KB for an AWR1843
// frame) are written and read back while they are in L2:
//  range: the channel's L chirps (a loop apart in the frame, prefetched two loops ahead), times the
//    range window while being copied into a small plan buffer (8 chirps), one batched FFT per 8
//    chirps into [loop][range] rows whose stride is an odd number of cache lines (a power-of-two
//    stride put the Doppler tile's column reads into a few L1 sets).
//  Doppler: per tile of T range bins (T*Nd*8 bytes ~ 16 KB, L1-sized) the tile is transposed into
//    the cube, [range][loop], 2 x 2 complex values per step, with the Doppler window times (-1)^l
//    applied (the (-1)^l modulation shifts the FFT output by Nd/2, so the Doppler fft-shift costs
//    nothing) and the loop sums of each range bin taken on the way; one batched in-place FFT; then,
//    while the tile is in L1, clutter removal as X[k] - m D[k] (m = loop mean, D = the spectrum of
//    the modulated Doppler window, precomputed: FFT((x - m) w) = FFT(x w) - m FFT(w)), |X|^2 summed
//    into the power map, and the next tile's cube lines prefetched for writing.
// Measured (bench/bench_chain.cpp, BM_RangeDoppler[Clutter]/awr1843, against the previous code
// (range FFT of the whole frame, then a separate loop-mean pass and the transpose per tile) in the
// same binary, alternating runs, contended 2-core host): 0.66-0.73x the time, with and without clutter
// removal. The per-channel order with the dense m D[k] pass and no write prefetch was 1.0-1.05x
// (no gain); adding the sparse D (3 bins for Hann) and the next tile's write prefetch gave the rest
// (not measured apart).
// The windowed copy, the transpose (8 x 8 complex values in registers) and the power sum have
// AVX-512 clones chosen at run time (same bits as the baseline-ISA code, see "kernels" below):
// BM_RangeDopplerClutter/awr1843 0.82-0.85x the time of the previous library, alternating runs,
// contended. What is left (perf, BM_FrameClutter): FFTW ~58 % of the frame (at its floor: the same
// plans in L1 with nothing around them cost as much; FFTW_PATIENT/EXHAUSTIVE found nothing faster
// than MEASURE), the strided reads of the input chirps ~15 % (they wait for memory: the prefetches
// stall on full miss buffers), transpose ~6.5 %, power sum ~5.4 %.
#include "drn/dsp/range_doppler_processor.hpp"

#include <fftw3.h>
#include <sys/mman.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <numbers>
#include <string>
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define DRN_RD_X86_CLONES 1
#endif

#include "drn/data/errors.hpp"

namespace drn {
namespace {

std::size_t round_up(std::size_t n, std::size_t m) { return (n + m - 1) / m * m; }

// Allocator of the frame-sized buffers (range spectra and the range-Doppler cube, ~3 MB each for an
// AWR1843 frame): 2 MB aligned and marked for transparent huge pages, so that their first touch costs
// a couple of page faults instead of ~750 (on the development VM a 4 KB fault costs ~10 us, so the
// two buffers' faults were ~15 ms of every `drn process` start). Small buffers: 64-byte aligned.
template <class T>
struct FrameBufferAllocator {
  using value_type = T;
  static constexpr std::size_t kHuge = std::size_t{2} << 20;
  FrameBufferAllocator() noexcept = default;
  template <class U>
  FrameBufferAllocator(const FrameBufferAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kHuge / 2) return static_cast<T*>(::operator new(bytes, std::align_val_t{64}));
    void* p = std::aligned_alloc(kHuge, round_up(bytes, kHuge));
    if (p == nullptr) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    ::madvise(p, round_up(bytes, kHuge), MADV_HUGEPAGE);  // advice only: ignored where THP is off
#endif
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) noexcept {
    if (n * sizeof(T) < kHuge / 2) {
      ::operator delete(p, std::align_val_t{64});
    } else {
      std::free(p);
    }
  }
  template <class U>
  bool operator==(const FrameBufferAllocator<U>&) const noexcept { return true; }
};
template <class T>
using FrameBuffer = std::vector<T, FrameBufferAllocator<T>>;

// Duplicate a real window so that it multiplies interleaved (re, im) floats element-wise.
std::vector<float, AlignedAllocator<float>> interleaved(const std::vector<float>& w, bool alternate_sign) {
  std::vector<float, AlignedAllocator<float>> out(2 * w.size());
  for (std::size_t i = 0; i < w.size(); ++i) {
    const float s = (alternate_sign && (i % 2 == 1)) ? -w[i] : w[i];
    out[2 * i] = s;
    out[2 * i + 1] = s;
  }
  return out;
}

// GCC/Clang vector of 4 floats: two interleaved complex values (SSE2 in the portable build).
typedef float V4f __attribute__((vector_size(16)));
inline V4f load4(const float* p) {
  V4f v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store4(float* p, V4f v) { std::memcpy(p, &v, sizeof v); }

// ---- kernels around the FFTs -------------------------------------------------------------------
// Three kernels move the data between the FFTW calls: the windowed copy of a chirp, the tile
// transpose (with the Doppler window and the loop sums) and the power sum. Each exists for the
// baseline ISA (SSE2 on x86-64, what the portable build compiles to) and as an AVX-512 clone chosen
// at run time (RangeDopplerConfig::Kernels). The clones do per element exactly the IEEE operations
// of the baseline code, in the same order (products, then the sum of the two squares, then the add
// to the map; loop sums pair by pair), and this file is compiled with -ffp-contract=off, so the two
// give the same bits (tests/dsp/test_range_doppler.cpp, KernelsGiveTheSameBits).
struct TileTranspose {
  const float* src;        // the tile's first range bin in the channel's range spectra, [loop][row]
  std::size_t row_floats;  // 2 * row stride of the spectra
  std::size_t t;           // range bins in the tile
  std::size_t loops;
  const float* wd;         // interleaved Doppler window times (-1)^l, 2 * loops + 4 floats
  float* tile;             // [bin][2 * nd] output rows
  std::size_t nd;
  float* sums;             // [2 * t] loop sums of each bin
};

// Bins [j0, t) of a tile: two range bins (j, j+1) by two loops (l, l+1) at a time, two 16-byte
// loads from two rows, two shuffles, two 16-byte stores into two tile rows.
void transpose_bins_portable(const TileTranspose& a, std::size_t j0) {
  const std::size_t row_floats = a.row_floats, nd = a.nd, loops = a.loops, t = a.t;
  const float* __restrict src = a.src;
  const float* __restrict wd = a.wd;
  float* __restrict tile = a.tile;
  float* __restrict sums = a.sums;
  const std::size_t lpairs = loops / 2;
  std::size_t j = j0;
  for (; j + 2 <= t; j += 2) {
    float* __restrict d0 = tile + j * 2 * nd;
    float* __restrict d1 = d0 + 2 * nd;
    V4f acc = {0.0f, 0.0f, 0.0f, 0.0f};
    for (std::size_t lp = 0; lp < lpairs; ++lp) {
      const std::size_t l = 2 * lp;
      const V4f x0 = load4(src + l * row_floats + 2 * j);
      const V4f x1 = load4(src + (l + 1) * row_floats + 2 * j);
      acc += x0 + x1;  // sums over loops of bins j, j+1 (the order differs from a plain loop: rounding only)
      const V4f w = load4(wd + 2 * l);
      typedef int V4i __attribute__((vector_size(16)));
      const V4f lo = __builtin_shuffle(x0, x1, V4i{0, 1, 4, 5});
      const V4f hi = __builtin_shuffle(x0, x1, V4i{2, 3, 6, 7});
      store4(d0 + 2 * l, lo * w);
      store4(d1 + 2 * l, hi * w);
    }
    if (loops % 2 == 1) {
      const std::size_t l = loops - 1;
      const float* s = src + l * row_floats + 2 * j;
      const float w = wd[2 * l];
      d0[2 * l] = s[0] * w;
      d0[2 * l + 1] = s[1] * w;
      d1[2 * l] = s[2] * w;
      d1[2 * l + 1] = s[3] * w;
      acc += load4(s);
    }
    store4(sums + 2 * j, acc);
  }
  for (; j < t; ++j) {  // an odd last bin of the last tile
    float* __restrict d0 = tile + j * 2 * nd;
    float re = 0.0f, im = 0.0f;
    for (std::size_t l = 0; l < loops; ++l) {
      const float* s = src + l * row_floats + 2 * j;
      d0[2 * l] = s[0] * wd[2 * l];
      d0[2 * l + 1] = s[1] * wd[2 * l];
      re += s[0];
      im += s[1];
    }
    sums[2 * j] = re;
    sums[2 * j + 1] = im;
  }
}

// dst[k] = src[k] * w[k], n floats (the range window applied while a chirp is copied).
void window_copy_portable(const float* __restrict src, const float* __restrict w, float* __restrict dst,
                          std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) dst[k] = src[k] * w[k];
}

// p[k] (=|+=) |x[k]|^2 over nd interleaved complex values.
void power_row_portable(const float* __restrict x, float* __restrict p, std::size_t nd, bool first) {
  if (first) {
    for (std::size_t k = 0; k < nd; ++k) p[k] = x[2 * k] * x[2 * k] + x[2 * k + 1] * x[2 * k + 1];
  } else {
    for (std::size_t k = 0; k < nd; ++k) p[k] += x[2 * k] * x[2 * k] + x[2 * k + 1] * x[2 * k + 1];
  }
}

#ifdef DRN_RD_X86_CLONES
#define DRN_AVX512 __attribute__((target("avx512f")))

// In-register transpose of 8 x 8 complex values (64-bit elements): r[i] holds loop l+i of bins
// j..j+7 on entry, bin j+i of loops l..l+7 on exit. Three stages of 8 shuffles.
DRN_AVX512 inline __attribute__((always_inline)) void transpose8x8_c64(__m512d r[8]) {
  __m512d t[8];
  for (int i = 0; i < 8; i += 2) {
    t[i] = _mm512_unpacklo_pd(r[i], r[i + 1]);      // [i,0 i+1,0 i,2 i+1,2 ...]
    t[i + 1] = _mm512_unpackhi_pd(r[i], r[i + 1]);  // [i,1 i+1,1 i,3 i+1,3 ...]
  }
  const __m512i lo2 = _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13);
  const __m512i hi2 = _mm512_setr_epi64(2, 3, 10, 11, 6, 7, 14, 15);
  __m512d u[8];
  for (int q = 0; q < 8; q += 4) {
    u[q] = _mm512_permutex2var_pd(t[q], lo2, t[q + 2]);      // cols 0, 4 of rows q..q+3
    u[q + 1] = _mm512_permutex2var_pd(t[q], hi2, t[q + 2]);  // cols 2, 6
    u[q + 2] = _mm512_permutex2var_pd(t[q + 1], lo2, t[q + 3]);  // cols 1, 5
    u[q + 3] = _mm512_permutex2var_pd(t[q + 1], hi2, t[q + 3]);  // cols 3, 7
  }
  r[0] = _mm512_shuffle_f64x2(u[0], u[4], 0x44);
  r[4] = _mm512_shuffle_f64x2(u[0], u[4], 0xEE);
  r[2] = _mm512_shuffle_f64x2(u[1], u[5], 0x44);
  r[6] = _mm512_shuffle_f64x2(u[1], u[5], 0xEE);
  r[1] = _mm512_shuffle_f64x2(u[2], u[6], 0x44);
  r[5] = _mm512_shuffle_f64x2(u[2], u[6], 0xEE);
  r[3] = _mm512_shuffle_f64x2(u[3], u[7], 0x44);
  r[7] = _mm512_shuffle_f64x2(u[3], u[7], 0xEE);
}

// Blocks of 8 bins x 8 loops: 8 full-line loads, the register transpose, 8 full-line stores. The
// loop sums are taken pair by pair as in the portable kernel (acc + (x_l + x_l+1)), 8 bins per add.
DRN_AVX512 void transpose_tile_avx512(const TileTranspose& a) {
  const std::size_t rf = a.row_floats, nd2 = 2 * a.nd, loops = a.loops;
  const std::size_t l8 = loops / 8 * 8;
  std::size_t j = 0;
  for (; j + 8 <= a.t; j += 8) {
    const float* s = a.src + 2 * j;
    float* d = a.tile + j * nd2;
    __m512 acc = _mm512_setzero_ps();
    for (std::size_t l = 0; l < l8; l += 8) {
      __m512d r[8];
      for (int i = 0; i < 8; ++i) r[i] = _mm512_loadu_pd(reinterpret_cast<const double*>(s + (l + i) * rf));
      for (int i = 0; i < 8; i += 2)
        acc = _mm512_add_ps(acc, _mm512_add_ps(_mm512_castpd_ps(r[i]), _mm512_castpd_ps(r[i + 1])));
      transpose8x8_c64(r);
      const __m512 w = _mm512_loadu_ps(a.wd + 2 * l);
      for (int c = 0; c < 8; ++c) _mm512_storeu_ps(d + c * nd2 + 2 * l, _mm512_mul_ps(_mm512_castpd_ps(r[c]), w));
    }
    std::size_t l = l8;
    auto scatter = [&](std::size_t ll) {  // loop ll of the 8 bins, scalar
      const float* x = s + ll * rf;
      const float w = a.wd[2 * ll];
      for (int c = 0; c < 8; ++c) {
        d[c * nd2 + 2 * ll] = x[2 * c] * w;
        d[c * nd2 + 2 * ll + 1] = x[2 * c + 1] * w;
      }
    };
    for (; l + 2 <= loops; l += 2) {
      acc = _mm512_add_ps(acc, _mm512_add_ps(_mm512_loadu_ps(s + l * rf), _mm512_loadu_ps(s + (l + 1) * rf)));
      scatter(l);
      scatter(l + 1);
    }
    if (l < loops) {
      acc = _mm512_add_ps(acc, _mm512_loadu_ps(s + l * rf));
      scatter(l);
    }
    _mm512_storeu_ps(a.sums + 2 * j, acc);
  }
  if (j < a.t) transpose_bins_portable(a, j);
}

DRN_AVX512 void window_copy_avx512(const float* __restrict src, const float* __restrict w, float* __restrict dst,
                                   std::size_t n) {
  std::size_t k = 0;
  for (; k + 16 <= n; k += 16) _mm512_storeu_ps(dst + k, _mm512_mul_ps(_mm512_loadu_ps(src + k), _mm512_loadu_ps(w + k)));
  for (; k < n; ++k) dst[k] = src[k] * w[k];
}

DRN_AVX512 void power_row_avx512(const float* __restrict x, float* __restrict p, std::size_t nd, bool first) {
  const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  const __m512i odd = _mm512_setr_epi32(1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31);
  std::size_t k = 0;
  for (; k + 16 <= nd; k += 16) {
    const __m512 a = _mm512_loadu_ps(x + 2 * k), b = _mm512_loadu_ps(x + 2 * k + 16);
    const __m512 re = _mm512_permutex2var_ps(a, even, b), im = _mm512_permutex2var_ps(a, odd, b);
    __m512 s = _mm512_add_ps(_mm512_mul_ps(re, re), _mm512_mul_ps(im, im));
    if (!first) s = _mm512_add_ps(_mm512_loadu_ps(p + k), s);
    _mm512_storeu_ps(p + k, s);
  }
  for (; k < nd; ++k) {
    const float s = x[2 * k] * x[2 * k] + x[2 * k + 1] * x[2 * k + 1];
    p[k] = first ? s : p[k] + s;
  }
}
#undef DRN_AVX512
#endif

struct RdKernels {
  const char* isa;
  void (*window_copy)(const float*, const float*, float*, std::size_t);
  void (*transpose_tile)(const TileTranspose&);
  void (*power_row)(const float*, float*, std::size_t, bool);
};
void transpose_tile_portable(const TileTranspose& a) { transpose_bins_portable(a, 0); }
constexpr RdKernels kPortableKernels{"baseline", window_copy_portable, transpose_tile_portable, power_row_portable};
#ifdef DRN_RD_X86_CLONES
constexpr RdKernels kAvx512Kernels{"avx512f", window_copy_avx512, transpose_tile_avx512, power_row_avx512};
#endif

const RdKernels& select_kernels(RangeDopplerConfig::Kernels choice) {
#ifdef DRN_RD_X86_CLONES
  if (choice == RangeDopplerConfig::Kernels::kFastest && __builtin_cpu_supports("avx512f")) return kAvx512Kernels;
#else
  (void)choice;
#endif
  return kPortableKernels;
}

constexpr std::size_t kPrefetchLoops = 2;
constexpr std::size_t kRangeBlock = 8;  // chirps per range FFT call (a 16 KB plan buffer at 256 samples)

class FftwRangeDopplerProcessor final : public RangeDopplerProcessor {
 public:
  explicit FftwRangeDopplerProcessor(const RangeDopplerConfig& config) : cfg_(config) {
    resolve_and_validate();
    const auto& s = cfg_.shape;
    ns_ = s.samples;
    loops_ = s.loops;
    virt_ = s.slots * s.rx;
    nr_ = cfg_.range_fft_size;
    nd_ = cfg_.doppler_fft_size;
    range_bins_ = cfg_.complex_adc ? nr_ : nr_ / 2;

    const auto wr = make_window(cfg_.range_window, ns_);
    const auto wd = make_window(cfg_.doppler_window, loops_);
    gains_.range = window_gains(wr);
    gains_.doppler = window_gains(wd);
    gains_.coherent_power_gain = gains_.range.sum * gains_.range.sum * gains_.doppler.sum * gains_.doppler.sum;
    gains_.noise_power_gain = gains_.range.sum_squares * gains_.doppler.sum_squares;
    if (cfg_.clutter_removal) gains_.noise_power_gain *= 1.0 - 1.0 / static_cast<double>(loops_);
    range_window2_ = interleaved(wr, false);
    range_window_real_.assign(wr.begin(), wr.end());
    doppler_window2_ = interleaved(wd, true);
    doppler_window2_.resize(2 * loops_ + 4, 0.0f);  // room for the pairwise reads of an odd loop count

    // Clutter removal after the Doppler FFT (see the file comment): the spectrum of the Doppler
    // window times (-1)^l, D[k] = sum_l wd[l] (-1)^l exp(-j 2 pi k l / nd), in double, then stored as
    // the two interleaved factors of the complex product m * D[k] (re/im pairs: {Dr, Dr} and {-Di, Di}).
    //   For the usual windows without Doppler zero padding (Hann, Hamming, Blackman on nd = L: their
    // spectra are a few cosine terms) D[k] is zero in exact arithmetic except on a handful of bins;
    // bins with |D[k]| <= eps sum|wd| are dropped and the others kept in a sparse list (their error
    // is at most eps |m| sum|wd|, the rounding of the float product m D[0] itself). With more than
    // nd/4 bins left (zero padding), the dense form is used.
    std::vector<std::complex<double>> dk(nd_);
    double sum_abs_wd = 0.0;
    for (float w : wd) sum_abs_wd += std::abs(static_cast<double>(w));
    const double drop = std::numeric_limits<float>::epsilon() * sum_abs_wd;
    std::size_t kept = 0;
    for (std::size_t k = 0; k < nd_; ++k) {
      double re = 0.0, im = 0.0;
      for (std::size_t l = 0; l < loops_; ++l) {
        const double w = (l % 2 == 1 ? -1.0 : 1.0) * wd[l];
        const double a = -2.0 * std::numbers::pi * static_cast<double>((k * l) % nd_) / static_cast<double>(nd_);
        re += w * std::cos(a);
        im += w * std::sin(a);
      }
      dk[k] = {re, im};
      if (std::abs(dk[k]) > drop) ++kept;
    }
    if (kept * 4 <= nd_) {
      for (std::size_t k = 0; k < nd_; ++k) {
        if (std::abs(dk[k]) > drop) {
          clutter_bins_.push_back(k);
          clutter_d_.emplace_back(static_cast<float>(dk[k].real()), static_cast<float>(dk[k].imag()));
        }
      }
    } else {
      clutter_dr2_.assign(2 * nd_, 0.0f);
      clutter_di2_.assign(2 * nd_, 0.0f);
      for (std::size_t k = 0; k < nd_; ++k) {
        clutter_dr2_[2 * k] = clutter_dr2_[2 * k + 1] = static_cast<float>(dk[k].real());
        clutter_di2_[2 * k] = static_cast<float>(-dk[k].imag());
        clutter_di2_[2 * k + 1] = static_cast<float>(dk[k].imag());
      }
    }

    // Range spectra of one channel: [loop][row_], row_ complex values per loop, the range FFT done
    // in place. row_ is a multiple of 8 complex (64 bytes, so every row and channel start is as
    // aligned as the planned buffer) holding the FFT input (nr complex, or nr real floats plus the
    // two of the r2c output's extra bin) and made an odd number of cache lines: the Doppler tiles
    // read a column of 64-byte lines down the loops, and an even (power-of-two) row stride would
    // put all of them in a few L1 sets.
    row_ = round_up(cfg_.complex_adc ? nr_ : nr_ / 2 + 1, 8);
    if ((row_ / 8) % 2 == 0) row_ += 8;
    chan_stride_ = loops_ * row_;
    range_block_ = std::min(loops_, kRangeBlock);
    in_row_floats_ = round_up(cfg_.complex_adc ? 2 * nr_ : nr_, 16);
    range_in_.assign(range_block_ * in_row_floats_, 0.0f);
    range_out_.assign(virt_ * chan_stride_, cf32{});
    channel_stride_ = round_up(range_bins_ * nd_, 8);
    cube_.assign(virt_ * channel_stride_, cf32{});
    tile_ = std::clamp<std::size_t>(2048 / nd_ / 4 * 4, 4, 64);
    tile_ = std::min(tile_, range_bins_);
    // Tile starts must stay 64-byte aligned: r0 * nd * 8 % 64 == 0 for r0 multiples of tile_.
    while ((tile_ * nd_) % 8 != 0 && tile_ < range_bins_) ++tile_;
    clutter_sum_.assign(2 * tile_ + 4, 0.0f);
    kernels_ = &select_kernels(cfg_.kernels);
    make_plans();
  }

  ~FftwRangeDopplerProcessor() override {
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    for (fftwf_plan p : {range_plan_, range_plan_rem_, doppler_plan_, doppler_plan_rem_}) {
      if (p) fftwf_destroy_plan(p);
    }
  }

  const RangeDopplerConfig& config() const override { return cfg_; }
  std::size_t range_bins() const override { return range_bins_; }
  std::size_t doppler_bins() const override { return nd_; }
  std::size_t virtual_channels() const override { return virt_; }
  const RangeDopplerGains& gains() const override { return gains_; }
  const FftPlanningReport& planning_report() const override { return planning_; }
  const char* kernel_isa() const override { return kernels_->isa; }

  // One channel at a time: its range spectra (one channel's worth, ~270 KB for 128 loops x 256
  // bins) are written and read back while they are in L2; run() reuses the first channel's slice
  // of range_out_ for every channel.
  void run(const FrameCube& frame, RangeDopplerPower& power) override {
    check_shape(frame);
    power.resize(range_bins_, nd_);
    for (std::size_t v = 0; v < virt_; ++v) {
      range_channel(frame, v, range_out_.data());
      doppler_channel(v, range_out_.data(), power);
    }
  }

  // The stage API keeps every channel's range spectra (its own slice of range_out_), so that the two
  // halves can be timed apart; each half then runs out of cache where run() does not.
  void range_stage(const FrameCube& frame) override {
    check_shape(frame);
    for (std::size_t v = 0; v < virt_; ++v) range_channel(frame, v, range_out_.data() + v * chan_stride_);
  }

  void doppler_stage(RangeDopplerPower& power) override {
    power.resize(range_bins_, nd_);
    for (std::size_t v = 0; v < virt_; ++v) doppler_channel(v, range_out_.data() + v * chan_stride_, power);
  }

  RangeDopplerCubeView cube() const override {
    return RangeDopplerCubeView{cube_.data(), virt_, range_bins_, nd_, channel_stride_};
  }

 private:
  void check_shape(const FrameCube& frame) const {
    if (!(frame.shape() == cfg_.shape)) {
      throw InputError("range-Doppler processor: frame shape (loops " + std::to_string(frame.shape().loops) +
                       ", slots " + std::to_string(frame.shape().slots) + ", rx " +
                       std::to_string(frame.shape().rx) + ", samples " + std::to_string(frame.shape().samples) +
                       ") differs from the configured shape (loops " + std::to_string(cfg_.shape.loops) +
                       ", slots " + std::to_string(cfg_.shape.slots) + ", rx " + std::to_string(cfg_.shape.rx) +
                       ", samples " + std::to_string(cfg_.shape.samples) + ")");
    }
  }

  // Range FFT of channel v: its L chirps, times the range window, copied kRangeBlock at a time into
  // a small plan buffer (rows of in_row_floats_, zero padding written once), then one batched FFT
  // per block writes them into the rows of `spec` ([loop][row_]).
  void range_channel(const FrameCube& frame, std::size_t v, cf32* spec) {
    const float* src_all = reinterpret_cast<const float*>(frame.data());
    const std::size_t chirp_floats = 2 * ns_;
    for (std::size_t l0 = 0; l0 < loops_; l0 += range_block_) {
      const std::size_t b = std::min(range_block_, loops_ - l0);
      for (std::size_t i = 0; i < b; ++i) {
        const std::size_t l = l0 + i;
        const float* __restrict src = src_all + 2 * (l * virt_ + v) * ns_;
        float* __restrict dst = range_in_.data() + i * in_row_floats_;
        // The chirps of one channel are a loop's worth of data apart (V chirps, 24 KB for an AWR1843
        // frame), a stride the hardware prefetchers do not follow from one chirp to the next: the
        // chirp kPrefetchLoops later in the channel's order (past the last loop: the next channel's
        // first chirps) is requested here, one 64-byte line at a time. (Measured: 2 is as good as 4,
        // 8 or 16 and better than 0 or 1; the input is read at the memory's pace, and prefetches
        // further ahead only wait longer for a free miss buffer.)
        {
          std::size_t la = l + kPrefetchLoops, va = v;
          if (la >= loops_) {
            la -= loops_;
            ++va;
          }
          if (va < virt_) {
            const float* ahead = src_all + 2 * (la * virt_ + va) * ns_;
            for (std::size_t k = 0; k < chirp_floats; k += 16) __builtin_prefetch(ahead + k);
          }
        }
        if (cfg_.complex_adc) {
          kernels_->window_copy(src, range_window2_.data(), dst, 2 * ns_);
        } else {
          const float* __restrict w = range_window_real_.data();
          for (std::size_t n = 0; n < ns_; ++n) dst[n] = src[2 * n] * w[n];
        }
      }
      fftwf_plan plan = b == range_block_ ? range_plan_ : range_plan_rem_;
      auto* out = reinterpret_cast<fftwf_complex*>(spec + l0 * row_);
      if (cfg_.complex_adc) {
        fftwf_execute_dft(plan, reinterpret_cast<fftwf_complex*>(range_in_.data()), out);
      } else {
        fftwf_execute_dft_r2c(plan, range_in_.data(), out);
      }
    }
  }

  // Doppler stage of channel v from its range spectra `spec`, one tile of t range bins at a time:
  // transpose [loop][range] -> [range][loop] into the cube with the Doppler window times (-1)^l
  // (the fft-shift) applied and the loop sums taken on the way, one batched in-place FFT, then in
  // one pass over the transformed tile (in L1): the clutter term m D[k] subtracted (m = loop mean)
  // and |X|^2 added to the power map.
  void doppler_channel(std::size_t v, const cf32* spec, RangeDopplerPower& power) {
    const std::size_t row_floats = 2 * row_;
    const float* __restrict wd = doppler_window2_.data();
    const bool clutter = cfg_.clutter_removal;
    for (std::size_t r0 = 0; r0 < range_bins_; r0 += tile_) {
      const std::size_t t = std::min(tile_, range_bins_ - r0);
      float* __restrict tile = reinterpret_cast<float*>(cube_.data() + v * channel_stride_ + r0 * nd_);
      const float* __restrict src = reinterpret_cast<const float*>(spec + r0);
      float* __restrict sums = clutter_sum_.data();
      kernels_->transpose_tile(TileTranspose{src, row_floats, t, loops_, wd, tile, nd_, sums});
      if (nd_ > loops_) {
        for (std::size_t jj = 0; jj < t; ++jj) std::fill(tile + jj * 2 * nd_ + 2 * loops_, tile + (jj + 1) * 2 * nd_, 0.0f);
      }
      auto* ct = reinterpret_cast<fftwf_complex*>(tile);
      fftwf_execute_dft(t == tile_ ? doppler_plan_ : doppler_plan_rem_, ct, ct);
      // Clutter term and non-coherent integration, fused while the tile is in cache. nd is even:
      // two Doppler bins per vector.
      const float inv_l = 1.0f / static_cast<float>(loops_);
      const float* __restrict dr2 = clutter_dr2_.empty() ? nullptr : clutter_dr2_.data();
      const float* __restrict di2 = clutter_di2_.empty() ? nullptr : clutter_di2_.data();
      const std::size_t next_r0 = r0 + t;
      const std::size_t next_v = next_r0 < range_bins_ ? v : v + 1;
      const float* next_tile =
          next_v < virt_ ? reinterpret_cast<const float*>(cube_.data() + next_v * channel_stride_ +
                                                          (next_r0 < range_bins_ ? next_r0 : 0) * nd_)
                         : nullptr;
      for (std::size_t jj = 0; jj < t; ++jj) {
        float* __restrict x = tile + jj * 2 * nd_;
        float* __restrict p = power.power.data() + (r0 + jj) * nd_;
        // The next tile's cube lines, requested for writing while this one is finished: the cube
        // (3 MB for an AWR1843 frame) is beyond L2, and the transpose's stores would otherwise wait
        // for each line to be read in.
        if (next_tile != nullptr) {
          const float* q = next_tile + jj * 2 * nd_;
          for (std::size_t i = 0; i < 2 * nd_; i += 16) __builtin_prefetch(q + i, 1);
        }
        if (clutter) {
          const float mr = sums[2 * jj] * inv_l, mi = sums[2 * jj + 1] * inv_l;
          if (dr2 == nullptr) {
            for (std::size_t b = 0; b < clutter_bins_.size(); ++b) {
              const std::size_t k = clutter_bins_[b];
              const float dr = clutter_d_[b].real(), di = clutter_d_[b].imag();
              x[2 * k] -= mr * dr - mi * di;
              x[2 * k + 1] -= mi * dr + mr * di;
            }
          } else {
            // X[k] - m D[k] = (xr - (mr Dr - mi Di), xi - (mi Dr + mr Di)): per re/im pair,
            // {mr, mi} * {Dr, Dr} + {mi, mr} * {-Di, Di}.
            const V4f m1 = {mr, mi, mr, mi};
            const V4f m2 = {mi, mr, mi, mr};
            for (std::size_t k = 0; k < nd_; k += 2) {
              V4f xv = load4(x + 2 * k);
              xv -= m1 * load4(dr2 + 2 * k) + m2 * load4(di2 + 2 * k);
              store4(x + 2 * k, xv);
            }
          }
        }
        kernels_->power_row(x, p, nd_, v == 0);
      }
    }
  }

  void resolve_and_validate() {
    auto& s = cfg_.shape;
    if (s.loops == 0 || s.slots == 0 || s.rx == 0 || s.samples == 0) {
      throw ConfigError("range-Doppler processor: frame shape has a zero dimension (loops " +
                        std::to_string(s.loops) + ", slots " + std::to_string(s.slots) + ", rx " +
                        std::to_string(s.rx) + ", samples " + std::to_string(s.samples) + ")");
    }
    if (cfg_.range_fft_size == 0) cfg_.range_fft_size = s.samples;
    if (cfg_.doppler_fft_size == 0) cfg_.doppler_fft_size = s.loops + (s.loops % 2);
    if (cfg_.range_fft_size < s.samples) {
      throw ConfigError("range_fft_size = " + std::to_string(cfg_.range_fft_size) +
                        ", expected >= the " + std::to_string(s.samples) + " ADC samples per chirp");
    }
    if (!cfg_.complex_adc && cfg_.range_fft_size % 2 != 0) {
      throw ConfigError("range_fft_size = " + std::to_string(cfg_.range_fft_size) +
                        ", expected an even size for a real ADC (positive half of the spectrum)");
    }
    if (cfg_.doppler_fft_size < s.loops || cfg_.doppler_fft_size % 2 != 0) {
      throw ConfigError("doppler_fft_size = " + std::to_string(cfg_.doppler_fft_size) +
                        ", expected an even size >= the " + std::to_string(s.loops) + " loops");
    }
    const std::size_t limit = std::size_t{1} << 30;
    if (s.size() > limit || cfg_.range_fft_size > (1u << 24) || cfg_.doppler_fft_size > (1u << 24)) {
      throw ConfigError("range-Doppler processor: cube too large for the int-sized FFTW interface");
    }
  }

  void make_plans() {
    // FFTW_NO_BUFFERING: FFTW's buffered solvers malloc a scratch buffer on every execute. MEASURE
    // picks them now and then when timings are noisy (seen on a loaded machine: 48-96 mallocs per
    // frame), which would break the no-allocation-per-frame promise; without them no plan allocates.
    const auto t0 = std::chrono::steady_clock::now();
    const bool measure = cfg_.rigor == FftPlanRigor::kMeasure;
    const unsigned flags = (measure ? FFTW_MEASURE : FFTW_ESTIMATE) | FFTW_NO_BUFFERING;
    const std::string& wisdom = measure ? cfg_.wisdom_file : std::string();
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    planning_.wisdom_loaded = fftw_import_wisdom_once_locked(wisdom);
    // With a wisdom file, each plan is first asked of the wisdom alone (FFTW_WISDOM_ONLY returns no
    // plan when the transform was never measured): a transform that had to be measured is what makes
    // the file worth rewriting.
    auto make = [&](auto&& plan_with) {
      fftwf_plan p = nullptr;
      if (!wisdom.empty()) p = plan_with(flags | FFTW_WISDOM_ONLY);
      if (p == nullptr) {
        p = plan_with(flags);
        planning_.measured = planning_.measured || measure;
      }
      return p;
    };
    const int nr = static_cast<int>(nr_);
    const int nd = static_cast<int>(nd_);
    // Range: blocks of range_block_ transforms (and the remainder block) from the plan buffer into
    // rows of one channel's spectra (distance row_ complex).
    const int row = static_cast<int>(row_);
    const int in_row = static_cast<int>(in_row_floats_);
    auto plan_range = [&](std::size_t howmany) {
      const int n = static_cast<int>(howmany);
      auto* out = reinterpret_cast<fftwf_complex*>(range_out_.data());
      if (cfg_.complex_adc) {
        return make([&](unsigned f) {
          return fftwf_plan_many_dft(1, &nr, n, reinterpret_cast<fftwf_complex*>(range_in_.data()), nullptr, 1,
                                     in_row / 2, out, nullptr, 1, row, FFTW_FORWARD, f);
        });
      }
      return make([&](unsigned f) {
        return fftwf_plan_many_dft_r2c(1, &nr, n, range_in_.data(), nullptr, 1, in_row, out, nullptr, 1, row, f);
      });
    };
    range_plan_ = plan_range(range_block_);
    const std::size_t range_rem = loops_ % range_block_;
    if (range_rem != 0) range_plan_rem_ = plan_range(range_rem);
    auto* c = reinterpret_cast<fftwf_complex*>(cube_.data());
    doppler_plan_ = make([&](unsigned f) {
      return fftwf_plan_many_dft(1, &nd, static_cast<int>(tile_), c, nullptr, 1, nd, c, nullptr, 1, nd,
                                 FFTW_FORWARD, f);
    });
    const std::size_t rem = range_bins_ % tile_;
    if (rem != 0) {
      doppler_plan_rem_ = make([&](unsigned f) {
        return fftwf_plan_many_dft(1, &nd, static_cast<int>(rem), c, nullptr, 1, nd, c, nullptr, 1, nd,
                                   FFTW_FORWARD, f);
      });
    }
    if (!range_plan_ || (range_rem != 0 && !range_plan_rem_) || !doppler_plan_ || (rem != 0 && !doppler_plan_rem_)) {
      throw ConfigError("FFTW could not plan the range/Doppler transforms (range " + std::to_string(nr_) +
                        ", Doppler " + std::to_string(nd_) + ")");
    }
    if (planning_.measured) planning_.wisdom_written = fftw_export_wisdom_locked(wisdom);
    // FFTW_MEASURE scribbles on the arrays: restore the zero padding of the range input rows.
    std::fill(range_in_.begin(), range_in_.end(), 0.0f);
    planning_.planning_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  RangeDopplerConfig cfg_;
  RangeDopplerGains gains_;
  FftPlanningReport planning_;
  std::size_t ns_ = 0, loops_ = 0, virt_ = 0, nr_ = 0, nd_ = 0, range_bins_ = 0;
  std::size_t row_ = 0, chan_stride_ = 0, channel_stride_ = 0, tile_ = 0, range_block_ = 0, in_row_floats_ = 0;
  AlignedVector<float> range_window2_, range_window_real_, doppler_window2_;
  AlignedVector<float> clutter_dr2_, clutter_di2_;  // dense form (empty when sparse)
  std::vector<std::size_t> clutter_bins_;           // sparse form: bins k with D[k] != 0
  std::vector<cf32> clutter_d_;
  AlignedVector<float> range_in_;
  FrameBuffer<cf32> range_out_;
  FrameBuffer<cf32> cube_;
  AlignedVector<float> clutter_sum_;
  const RdKernels* kernels_ = nullptr;
  fftwf_plan range_plan_ = nullptr;
  fftwf_plan range_plan_rem_ = nullptr;
  fftwf_plan doppler_plan_ = nullptr;
  fftwf_plan doppler_plan_rem_ = nullptr;
};

}  // namespace

RangeDopplerConfig RangeDopplerConfig::from_radar(const RadarConfig& radar) {
  RangeDopplerConfig c;
  c.shape = radar.cube_shape();
  c.complex_adc = radar.complex_adc();
  c.clutter_removal = radar.clutter_removal;
  return c;
}

std::unique_ptr<RangeDopplerProcessor> make_range_doppler_processor(const RangeDopplerConfig& config) {
  return std::make_unique<FftwRangeDopplerProcessor>(config);
}

double range_bin_to_m(const RadarConfig& radar, std::size_t range_fft_size, double bin) {
  const auto& p = radar.profile();
  return bin * kSpeedOfLight_mps * p.sample_rate_hz / (2.0 * p.slope_hz_per_s * static_cast<double>(range_fft_size));
}

double doppler_bin_to_mps(const RadarConfig& radar, std::size_t doppler_fft_size, double signed_bin) {
  const double m = static_cast<double>(radar.num_slots());
  return signed_bin * radar.wavelength_m() / (2.0 * static_cast<double>(doppler_fft_size) * m * radar.chirp_period_s());
}

}  // namespace drn
