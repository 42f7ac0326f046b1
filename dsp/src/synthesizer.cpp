// Chirp-train synthesizer (synthesizer.hpp states the model and the calibration).
//
// Per chirp (loop l, slot m) the scatterer states are evaluated once at t(l, m); per RX channel the
// tones of every scatterer and every TX antenna of the slot are accumulated into a planar float
// buffer of Ns samples by phasor recurrences, thermal noise is added, then the chirp is quantised
// and interleaved into the cube. Everything lives in buffers sized at construction.
#include "drn/dsp/synthesizer.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <numbers>

#include "drn/data/errors.hpp"

namespace drn {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kMinRange_m = 1e-3;  // a scatterer closer than this to the array is skipped (u undefined)

double db_to_linear(double db) { return std::pow(10.0, db / 10.0); }
double dbm_to_w(double dbm) { return 1e-3 * db_to_linear(dbm); }

// ---- random numbers -------------------------------------------------------------------------
// Streams are keyed by (seed, frame key, chirp, purpose) through SplitMix64, so any chirp of any
// frame can be regenerated on its own (deterministic whatever the threading or call order).

std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::uint64_t stream_key(std::uint64_t seed, std::uint64_t frame_key, std::uint64_t chirp, std::uint64_t purpose) {
  std::uint64_t s = seed;
  std::uint64_t k = splitmix64(s) ^ frame_key;
  k = splitmix64(k) ^ chirp;
  k = splitmix64(k) ^ purpose;
  return splitmix64(k);
}

enum Purpose : std::uint64_t { kThermal = 1, kPhaseNoise = 2, kSwerling = 3 };

/// xoshiro256+ (Blackman & Vigna), scalar, for the few draws outside the noise kernel.
class Xoshiro256 {
 public:
  explicit Xoshiro256(std::uint64_t key) {
    for (auto& w : s_) w = splitmix64(key);
  }
  std::uint64_t next() {
    const std::uint64_t result = s_[0] + s_[3];
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = std::rotl(s_[3], 45);
    return result;
  }
  /// Uniform in (0, 1] from the top 53 bits.
  double uniform_open0() { return (static_cast<double>(next() >> 11) + 1.0) * 0x1.0p-53; }
  /// Standard complex circular Gaussian, E|z|^2 = 1 (Box-Muller in double).
  std::complex<double> complex_normal() {
    const double r = std::sqrt(-std::log(uniform_open0()));
    const double theta = kTwoPi * uniform_open0();
    return {r * std::cos(theta), r * std::sin(theta)};
  }
  double normal() { return std::sqrt(2.0) * complex_normal().real(); }

 private:
  std::uint64_t s_[4];
};

// Four-lane vectors (GCC/Clang vector extensions), the native width of SSE2 so that they stay in
// registers (wider generic vectors are split late and spill on SSE2-only builds).
using f32x4 = float __attribute__((vector_size(16)));
using i32x4 = std::int32_t __attribute__((vector_size(16)));
using u32x4 = std::uint32_t __attribute__((vector_size(16)));
constexpr std::size_t kWidth = 4;
inline f32x4 load4(const float* p) {
  f32x4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store4(float* p, f32x4 v) { std::memcpy(p, &v, sizeof v); }

/// Four independent xoshiro128+ lanes stepped together. Only the top 24 bits of each output are
/// used (the low bits of the '+' scrambler are weak).
struct LaneRng {
  u32x4 s0, s1, s2, s3;
  explicit LaneRng(std::uint64_t key) {
    alignas(16) std::uint32_t w[4][kWidth];
    for (std::size_t k = 0; k < kWidth; ++k) {
      const std::uint64_t a = splitmix64(key), b = splitmix64(key);
      w[0][k] = static_cast<std::uint32_t>(a);
      w[1][k] = static_cast<std::uint32_t>(a >> 32);
      w[2][k] = static_cast<std::uint32_t>(b);
      w[3][k] = static_cast<std::uint32_t>(b >> 32) | 1u;  // never the all-zero state
    }
    std::memcpy(&s0, w[0], sizeof s0);
    std::memcpy(&s1, w[1], sizeof s1);
    std::memcpy(&s2, w[2], sizeof s2);
    std::memcpy(&s3, w[3], sizeof s3);
  }
  u32x4 next() {
    const u32x4 result = s0 + s3;
    const u32x4 t = s1 << 9;
    s2 ^= s0;
    s3 ^= s1;
    s1 ^= s2;
    s0 ^= s3;
    s2 ^= t;
    s3 = (s3 << 11) | (s3 >> 21);
    return result;
  }
};

/// Adds `count` samples of complex circular Gaussian noise with E|z|^2 = sigma^2 to (re, im).
/// Box-Muller: z = sigma sqrt(-ln u1) exp(j theta), theta = 2 pi u2 - pi, with u1 = (k + 1) 2^-24
/// in (0, 1] and u2 = k' 2^-24 in [0, 1) from two 24-bit draws. ln via the exponent plus the atanh
/// series of the mantissa folded into [sqrt(1/2), sqrt(2)) (|s| <= 0.172, truncation after s^9
/// < 1e-9); cos/sin of theta via the half angle phi = theta / 2 in [-pi/2, pi/2) and Taylor series
/// to phi^12 / phi^13 (truncation < 7e-9), then cos = c^2 - s^2, sin = 2 s c. Branch-free; float
/// rounding (~1e-7) dominates, far below what any statistic of the noise resolves. The radius is
/// cut at sqrt(24 ln 2) = 4.08 sigma (u1 >= 2^-24), probability 2^-24 per sample.
template <class F, class I, class U>
__attribute__((always_inline)) inline void box_muller(const U& a, const U& b, float sigma, F& zr, F& zi) {
  // u1 = 2^e m, m in [1, 2), folded into [sqrt(1/2), sqrt(2)) with integer ops on the bits
  // (halving m is subtracting one from its exponent field).
  const F u1 = __builtin_convertvector((I)((a >> 8) + 1u), F) * 0x1.0p-24f;
  const I bits = (I)u1;
  const I mant = bits & 0x007FFFFF;
  const I big = mant > 0x003504F3;  // m > sqrt(2) (0x3FB504F3): all ones (-1) or 0
  const I e = ((bits >> 23) - 127) - big;
  const F m = (F)((mant | 0x3F800000) - (big & 0x00800000));
  const F s = (m - 1.0f) / (m + 1.0f);
  const F s2 = s * s;
  const F ln_m = 2.0f * s * (1.0f + s2 * (1.0f / 3 + s2 * (1.0f / 5 + s2 * (1.0f / 7 + s2 * (1.0f / 9)))));
  // -ln u >= 0; |.| removes a rounding-level negative value at u = 1 before the square root.
  const F minus_ln_u = (F)((I)(__builtin_convertvector(e, F) * 0.693147181f + ln_m) & 0x7FFFFFFF);
  F r;
  for (std::size_t k = 0; k < sizeof(F) / sizeof(float); ++k) r[k] = std::sqrt(minus_ln_u[k]);  // sqrtps
  r *= sigma;
  const F phi = __builtin_convertvector((I)(b >> 8), F) * (3.14159265f * 0x1.0p-24f) - 1.57079633f;
  const F p2 = phi * phi;
  const F sn = phi * (1.0f + p2 * (-1.0f / 6 + p2 * (1.0f / 120 + p2 * (-1.0f / 5040 + p2 * (1.0f / 362880 +
               p2 * (-1.0f / 39916800 + p2 * (1.0f / 6227020800.0f)))))));
  const F cs = 1.0f + p2 * (-0.5f + p2 * (1.0f / 24 + p2 * (-1.0f / 720 + p2 * (1.0f / 40320 +
               p2 * (-1.0f / 3628800 + p2 * (1.0f / 479001600.0f))))));
  zr = r * (cs * cs - sn * sn);
  zi = r * (2.0f * sn * cs);
}

void add_complex_noise(float* re, float* im, std::size_t count, float sigma, LaneRng& rng) {
  for (std::size_t n0 = 0; n0 < count; n0 += kWidth) {
    const u32x4 a = rng.next();
    const u32x4 b = rng.next();
    f32x4 zr, zi;
    box_muller<f32x4, i32x4, u32x4>(a, b, sigma, zr, zi);
    if (n0 + kWidth <= count) {
      store4(re + n0, load4(re + n0) + zr);
      store4(im + n0, load4(im + n0) + zi);
    } else {
      for (std::size_t k = 0; n0 + k < count; ++k) {
        re[n0 + k] += zr[k];
        im[n0 + k] += zi[k];
      }
    }
  }
}

#if defined(__x86_64__) || defined(__i386__)
#define DRN_SYNTH_AVX2 1
// The same computation eight lanes at a time on AVX2 machines: two consecutive draws of the
// four-lane generator fill one eight-lane vector and the results go to the same samples, and the
// arithmetic is the same IEEE operations (no FMA is enabled, so nothing is contracted). The cube is
// therefore bit-identical to the portable path (tested).
using f32x8 = float __attribute__((vector_size(32)));
using i32x8 = std::int32_t __attribute__((vector_size(32)));
using u32x8 = std::uint32_t __attribute__((vector_size(32)));

__attribute__((target("avx2"))) void add_complex_noise_avx2(float* re, float* im, std::size_t count, float sigma,
                                                            LaneRng& rng) {
  std::size_t n0 = 0;
  for (; n0 + 2 * kWidth <= count; n0 += 2 * kWidth) {
    const u32x4 a0 = rng.next(), b0 = rng.next(), a1 = rng.next(), b1 = rng.next();
    const u32x8 a = __builtin_shufflevector(a0, a1, 0, 1, 2, 3, 4, 5, 6, 7);
    const u32x8 b = __builtin_shufflevector(b0, b1, 0, 1, 2, 3, 4, 5, 6, 7);
    f32x8 zr, zi, x;
    box_muller<f32x8, i32x8, u32x8>(a, b, sigma, zr, zi);
    std::memcpy(&x, re + n0, sizeof x);
    x += zr;
    std::memcpy(re + n0, &x, sizeof x);
    std::memcpy(&x, im + n0, sizeof x);
    x += zi;
    std::memcpy(im + n0, &x, sizeof x);
  }
  if (n0 < count) add_complex_noise(re + n0, im + n0, count - n0, sigma, rng);
}
#endif

// ---- tones ----------------------------------------------------------------------------------

/// Adds z0 w^n, n = 0..count-1, to (re, im) [times pn[n] when kWithPhaseNoise]. Eight float lanes
/// (two vectors of four) start at z0 w^k and step by w^8; every kBlock samples the lanes restart
/// from a double-precision recurrence, so the float error is bounded by at most kBlock/8 - 1 = 7
/// lane steps (each adds the rounding of w^8 and of one complex product, ~2.5e-7 relative):
/// < 2e-6 of the amplitude, whatever Ns (measured in tests/dsp/test_synthesizer.cpp).
constexpr std::size_t kLanes = 8;
constexpr std::size_t kBlock = 64;

/// The double-precision part of a tone: w^k for the eight lanes, w^8 and w^64.
struct ToneSteps {
  std::complex<double> wk[kLanes];
  std::complex<double> w8, w_block;
  explicit ToneSteps(std::complex<double> w) {
    wk[0] = 1.0;
    for (std::size_t k = 1; k < kLanes; ++k) wk[k] = wk[k - 1] * w;
    w8 = wk[kLanes - 1] * w;
    w_block = w8;
    for (std::size_t b = kLanes; b < kBlock; b *= 2) w_block *= w_block;  // w^64
  }
  /// Lane starts z_block w^k, rounded to float.
  void starts(std::complex<double> z_block, float* re, float* im) const {
    for (std::size_t k = 0; k < kLanes; ++k) {
      const std::complex<double> z = z_block * wk[k];
      re[k] = static_cast<float>(z.real());
      im[k] = static_cast<float>(z.imag());
    }
  }
};

/// The last partial group (< 8 samples) of a block, from the lanes' current values.
template <bool kWithPhaseNoise>
inline void add_tone_tail(float* re, float* im, std::size_t n, std::size_t end, const float* lr, const float* li,
                          const float* pn_re, const float* pn_im) {
  for (std::size_t k = 0; n < end; ++n, ++k) {
    if constexpr (kWithPhaseNoise) {
      re[n] += lr[k] * pn_re[n] - li[k] * pn_im[n];
      im[n] += lr[k] * pn_im[n] + li[k] * pn_re[n];
    } else {
      re[n] += lr[k];
      im[n] += li[k];
    }
  }
}

/// Adds z0 w^n, n = 0..count-1, to (re, im) [times pn[n] when kWithPhaseNoise]. Eight float lanes
/// (two vectors of four) start at z0 w^k and step by w^8; every kBlock samples the lanes restart
/// from a double-precision recurrence, so the float error is bounded by at most kBlock/8 - 1 = 7
/// lane steps (each adds the rounding of w^8 and of one complex product, ~2.5e-7 relative):
/// < 2e-6 of the amplitude, whatever Ns (measured in tests/dsp/test_synthesizer.cpp).
template <bool kWithPhaseNoise>
void add_tone(float* re, float* im, std::size_t count, std::complex<double> z0, std::complex<double> w,
              const float* pn_re = nullptr, const float* pn_im = nullptr) {
  const ToneSteps steps(w);
  const f32x4 step_re = f32x4{} + static_cast<float>(steps.w8.real());
  const f32x4 step_im = f32x4{} + static_cast<float>(steps.w8.imag());
  std::complex<double> z_block = z0;
  for (std::size_t b0 = 0; b0 < count; b0 += kBlock) {
    alignas(32) float lr[kLanes], li[kLanes];
    steps.starts(z_block, lr, li);
    // Lanes 0-3 (a) and 4-7 (b), loaded whole so they stay in registers.
    f32x4 ar = load4(lr), ai = load4(li), br = load4(lr + 4), bi = load4(li + 4);
    const std::size_t end = std::min(count, b0 + kBlock);
    std::size_t n = b0;
    for (; n + kLanes <= end; n += kLanes) {
      if constexpr (kWithPhaseNoise) {
        const f32x4 pa_r = load4(pn_re + n), pa_i = load4(pn_im + n);
        const f32x4 pb_r = load4(pn_re + n + 4), pb_i = load4(pn_im + n + 4);
        store4(re + n, load4(re + n) + (ar * pa_r - ai * pa_i));
        store4(im + n, load4(im + n) + (ar * pa_i + ai * pa_r));
        store4(re + n + 4, load4(re + n + 4) + (br * pb_r - bi * pb_i));
        store4(im + n + 4, load4(im + n + 4) + (br * pb_i + bi * pb_r));
      } else {
        store4(re + n, load4(re + n) + ar);
        store4(im + n, load4(im + n) + ai);
        store4(re + n + 4, load4(re + n + 4) + br);
        store4(im + n + 4, load4(im + n + 4) + bi);
      }
      const f32x4 ta = ar * step_re - ai * step_im;
      ai = ar * step_im + ai * step_re;
      ar = ta;
      const f32x4 tb = br * step_re - bi * step_im;
      bi = br * step_im + bi * step_re;
      br = tb;
    }
    if (n < end) {
      store4(lr, ar);
      store4(lr + 4, br);
      store4(li, ai);
      store4(li + 4, bi);
      add_tone_tail<kWithPhaseNoise>(re, im, n, end, lr, li, pn_re, pn_im);
    }
    z_block *= steps.w_block;
  }
}

#ifdef DRN_SYNTH_AVX2
__attribute__((target("avx2"))) inline f32x8 ld(const float* p) {
  f32x8 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
__attribute__((target("avx2"))) inline void st(float* p, f32x8 v) { std::memcpy(p, &v, sizeof v); }

/// add_tone with the eight lanes in one AVX register; the same operations lane by lane.
template <bool kWithPhaseNoise>
__attribute__((target("avx2"))) void add_tone_avx2(float* re, float* im, std::size_t count, std::complex<double> z0,
                                                   std::complex<double> w, const float* pn_re = nullptr,
                                                   const float* pn_im = nullptr) {
  const ToneSteps steps(w);
  const f32x8 step_re = f32x8{} + static_cast<float>(steps.w8.real());
  const f32x8 step_im = f32x8{} + static_cast<float>(steps.w8.imag());
  std::complex<double> z_block = z0;
  for (std::size_t b0 = 0; b0 < count; b0 += kBlock) {
    alignas(32) float lr[kLanes], li[kLanes];
    steps.starts(z_block, lr, li);
    f32x8 ar = ld(lr), ai = ld(li);
    const std::size_t end = std::min(count, b0 + kBlock);
    std::size_t n = b0;
    for (; n + kLanes <= end; n += kLanes) {
      if constexpr (kWithPhaseNoise) {
        const f32x8 p_r = ld(pn_re + n), p_i = ld(pn_im + n);
        st(re + n, ld(re + n) + (ar * p_r - ai * p_i));
        st(im + n, ld(im + n) + (ar * p_i + ai * p_r));
      } else {
        st(re + n, ld(re + n) + ar);
        st(im + n, ld(im + n) + ai);
      }
      const f32x8 t = ar * step_re - ai * step_im;
      ai = ar * step_im + ai * step_re;
      ar = t;
    }
    if (n < end) {
      st(lr, ar);
      st(li, ai);
      add_tone_tail<kWithPhaseNoise>(re, im, n, end, lr, li, pn_re, pn_im);
    }
    z_block *= steps.w_block;
  }
}
#endif

/// exp(j 2 pi cycles) with the whole cycles removed first, so a phase of 10^5 cycles keeps its
/// fractional part to double precision.
std::complex<double> unit_phasor_cycles(double cycles) {
  const double frac = cycles - std::floor(cycles);
  return std::polar(1.0, kTwoPi * frac);
}

/// exp(j x) for |x| <= 0.05 rad by its Taylor series to x^8 (truncation |x|^9 / 9! < 6e-18): the
/// antenna part of the beat-frequency step, S (p_tx + p_rx).u / (c fs) cycles, is of order 1e-4 rad,
/// so the step needs one sincos per scatterer and chirp instead of one per virtual channel.
std::complex<double> small_phasor(double x) {
  if (std::abs(x) > 0.05) return std::polar(1.0, x);
  const double x2 = x * x;
  const double c = 1.0 - x2 / 2 * (1.0 - x2 / 12 * (1.0 - x2 / 30 * (1.0 - x2 / 56)));
  const double s = x * (1.0 - x2 / 6 * (1.0 - x2 / 20 * (1.0 - x2 / 42 * (1.0 - x2 / 72))));
  return {c, s};
}

/// Writes (re, im) as interleaved complex samples to `dst`; with `quantise`, each part rounded to
/// the nearest integer (ties to even, the FPU's default mode, via the 1.5 * 2^23 trick after a
/// pre-clip to |x| < 2^22) and clipped to [lo, hi]. Returns the number of samples with I or Q clipped.
std::size_t write_chirp(cf32* dst, const float* re, const float* im, std::size_t count, bool quantise, float lo,
                        float hi) {
  float* out = reinterpret_cast<float*>(dst);  // std::complex<float> is layout-compatible with float[2]
  constexpr float kMagic = 12582912.0f;        // 1.5 * 2^23
  std::size_t clipped = 0;
  std::size_t n = 0;
  for (; n + kWidth <= count; n += kWidth) {
    f32x4 r = load4(re + n), i = load4(im + n);
    if (quantise) {
      auto round_clip = [&](f32x4 x, i32x4& hit) {
        x = x < lo - 1.0f ? lo - 1.0f : x;
        x = x > hi + 1.0f ? hi + 1.0f : x;
        const f32x4 rounded = (x + kMagic) - kMagic;  // not folded: no -ffast-math, no reassociation
        const f32x4 clamped_lo = rounded < lo ? lo : rounded;
        const f32x4 clamped = clamped_lo > hi ? hi : clamped_lo;
        hit |= clamped != rounded;
        return clamped;
      };
      i32x4 hit = {0, 0, 0, 0};
      r = round_clip(r, hit);
      i = round_clip(i, hit);
      for (std::size_t k = 0; k < kWidth; ++k) clipped += hit[k] != 0;
    }
    store4(out + 2 * n, __builtin_shufflevector(r, i, 0, 4, 1, 5));
    store4(out + 2 * n + 4, __builtin_shufflevector(r, i, 2, 6, 3, 7));
  }
  for (; n < count; ++n) {
    float r = re[n], i = im[n];
    if (quantise) {
      auto round_clip = [&](float x, bool& hit) {
        x = std::min(std::max(x, lo - 1.0f), hi + 1.0f);
        const float rounded = (x + kMagic) - kMagic;
        const float clamped = std::min(std::max(rounded, lo), hi);
        hit = hit || clamped != rounded;
        return clamped;
      };
      bool hit = false;
      r = round_clip(r, hit);
      i = round_clip(i, hit);
      clipped += hit;
    }
    out[2 * n] = r;
    out[2 * n + 1] = i;
  }
  return clipped;
}

Eigen::Vector3d antenna_m(double h_half_wl, double v_half_wl, double lambda_m) {
  return Eigen::Vector3d(h_half_wl * lambda_m / 2.0, v_half_wl * lambda_m / 2.0, 0.0);
}

}  // namespace

ChirpTrainSynthesizer::ChirpTrainSynthesizer(const RadarConfig& config, KernelChoice kernels) {
#ifdef DRN_SYNTH_AVX2
  use_avx2_ = kernels == KernelChoice::kFastest && __builtin_cpu_supports("avx2");
#else
  (void)kernels;
#endif
  const ProfileConfig& p = config.profile();
  shape_ = config.cube_shape();
  complex_adc_ = config.complex_adc();
  f_a_hz_ = config.carrier_at_first_sample_hz();
  slope_hz_per_s_ = p.slope_hz_per_s;
  fs_hz_ = p.sample_rate_hz;
  tc_s_ = config.chirp_period_s();
  lambda_m_ = config.wavelength_m();
  frame_period_s_ = config.frame.frame_period_s;

  const AntennaGeometry& g = config.geometry;
  if (g.tx_h.size() != g.tx_v.size() || g.rx_h.size() != g.rx_v.size()) {
    throw ConfigError(config.source + ": antenna geometry '" + g.board + "' has h and v lists of different lengths");
  }
  slot_tx_.resize(shape_.slots);
  for (std::size_t m = 0; m < shape_.slots; ++m) {
    const std::uint32_t mask = config.slot_tx_mask(static_cast<int>(m));
    for (std::size_t bit = 0; bit < 32; ++bit) {
      if (((mask >> bit) & 1u) == 0) continue;
      if (bit >= g.tx_h.size()) {
        throw ConfigError(config.source + ": chirp slot " + std::to_string(m) + " uses TX" + std::to_string(bit) +
                          " (mask " + std::to_string(mask) + ") but geometry '" + g.board + "' has " +
                          std::to_string(g.tx_h.size()) + " TX antennas");
      }
      slot_tx_[m].push_back(antenna_m(g.tx_h[bit], g.tx_v[bit], lambda_m_));
    }
    total_tx_slots_ += slot_tx_[m].size();
  }
  for (std::size_t bit = 0; bit < 32; ++bit) {
    if (((config.rx_mask >> bit) & 1u) == 0) continue;
    if (bit >= g.rx_h.size()) {
      throw ConfigError(config.source + ": rxMask " + std::to_string(config.rx_mask) + " enables RX" +
                        std::to_string(bit) + " but geometry '" + g.board + "' has " +
                        std::to_string(g.rx_h.size()) + " RX antennas");
    }
    rx_.push_back(antenna_m(g.rx_h[bit], g.rx_v[bit], lambda_m_));
  }

  const RadarHardware& hw = config.hardware;
  if (hw.adc_bits < 2 || hw.adc_bits > 16) {
    throw ConfigError(config.source + ": adc_bits " + std::to_string(hw.adc_bits) + " is not in [2, 16]");
  }
  tx_power_w_ = dbm_to_w(hw.tx_power_dbm - p.tx_power_backoff_db);
  const double four_pi_cubed = std::pow(4.0 * std::numbers::pi, 3);
  gain_factor_ = tx_power_w_ * db_to_linear(hw.tx_antenna_gain_dbi) * db_to_linear(hw.rx_antenna_gain_dbi) *
                 lambda_m_ * lambda_m_ / (four_pi_cubed * db_to_linear(hw.system_loss_db));
  noise_power_w_ = kBoltzmann_J_per_K * kT0_K * db_to_linear(hw.noise_figure_db) * fs_hz_;
  full_scale_counts_ = std::ldexp(1.0, hw.adc_bits - 1);
  counts2_per_watt_ = db_to_linear(p.rx_gain_db) * full_scale_counts_ * full_scale_counts_ / dbm_to_w(hw.adc_full_scale_dbm);
  // Wiener LO phase with two-sided PSD S(f) = D / (2 pi f)^2, which equals the single-sideband
  // L(f) of the datasheet at its offset: D = 4 pi^2 f^2 L(f), here at f = 1 MHz.
  const double f_ref_hz = 1e6;
  phase_noise_diffusion_rad2_per_s_ = 4.0 * std::numbers::pi * std::numbers::pi * f_ref_hz * f_ref_hz *
                                      db_to_linear(hw.phase_noise_dbc_per_hz);

  acc_re_.assign(shape_.rx * shape_.samples, 0.0f);
  acc_im_.assign(shape_.rx * shape_.samples, 0.0f);
  pn_re_.assign(shape_.samples, 0.0f);
  pn_im_.assign(shape_.samples, 0.0f);
}

double ChirpTrainSynthesizer::received_power_w(double rcs_m2, double range_m) const {
  const double r2 = range_m * range_m;
  return gain_factor_ * rcs_m2 / (r2 * r2);
}

double ChirpTrainSynthesizer::amplitude_counts(double rcs_m2, double range_m) const {
  return std::sqrt(received_power_w(rcs_m2, range_m) * counts2_per_watt_);
}

SynthesisStats ChirpTrainSynthesizer::synthesize_frame(const Scene& scene, std::size_t frame_index,
                                                       std::uint64_t seed, FrameCube& out) {
  return synthesize_frame_at(scene, static_cast<double>(frame_index) * frame_period_s_, frame_index, seed, out);
}

namespace {
/// Scatterer states of every target at time t, array frame, concatenated in scene order.
void scene_states_at(const Scene& scene, double t_s, std::span<ScattererState> out) {
  std::size_t offset = 0;
  for (const Target& target : scene.targets) {
    const std::size_t n = target.source->scatterer_count();
    const std::span<ScattererState> part = out.subspan(offset, n);
    target.source->scatterers_at(t_s, part);
    if (scene.radar_pose) {
      for (auto& s : part) s.position_m = scene.radar_pose->to_array(s.position_m, t_s);
    }
    offset += n;
  }
}
}  // namespace

SynthesisStats ChirpTrainSynthesizer::synthesize_frame_at(const Scene& scene, double t_frame_s,
                                                          std::uint64_t noise_key, std::uint64_t seed,
                                                          FrameCube& out) {
  if (!(out.shape() == shape_)) out.reshape(shape_);
  std::size_t total = 0;
  for (const Target& t : scene.targets) total += t.source->scatterer_count();
  if (states_.size() < total) {  // grows only, so a steady scene allocates nothing per frame
    states_.resize(total);
    frame_start_states_.resize(total);
    gains_.resize(total);
  }
  // Swerling draws of this frame: one complex gain per scatterer, from the frame's own stream.
  {
    Xoshiro256 rng(stream_key(seed, noise_key, 0, kSwerling));
    std::size_t i = 0;
    for (const Target& t : scene.targets) {
      for (std::size_t s = 0; s < t.source->scatterer_count(); ++s, ++i) {
        gains_[i] = t.swerling == SwerlingCase::k1 ? rng.complex_normal() : std::complex<double>(1.0, 0.0);
      }
    }
  }
  if (!scene.options.range_migration) {
    scene_states_at(scene, t_frame_s, std::span(frame_start_states_).first(total));
  }
  SynthesisStats stats;
  for (std::size_t l = 0; l < shape_.loops; ++l) {
    for (std::size_t m = 0; m < shape_.slots; ++m) {
      const std::size_t chirp = l * shape_.slots + m;
      const double t_s = t_frame_s + static_cast<double>(chirp) * tc_s_;
      synthesize_chirp(scene, total, l, m, t_s, stream_key(seed, noise_key, chirp + 1, 0), out, stats);
    }
  }
  return stats;
}

void ChirpTrainSynthesizer::synthesize_chirp(const Scene& scene, std::size_t total, std::size_t loop,
                                             std::size_t slot, double t_s, std::uint64_t chirp_key, FrameCube& out,
                                             SynthesisStats& stats) {
  const std::size_t ns = shape_.samples;
  const SynthesisOptions& opt = scene.options;
  const std::span<ScattererState> states = std::span(states_).first(total);
  scene_states_at(scene, t_s, states);

  // Phase noise: the LO phase increments over this chirp (plus the longest delay before it) are
  // common to all scatterers and channels (one LO feeds every TX and RX).
  std::size_t pn_history = 0;
  Xoshiro256 pn_rng(chirp_key ^ kPhaseNoise);
  const double ts_s = 1.0 / fs_hz_;
  if (opt.phase_noise) {
    double tau_max = 0.0;
    for (const auto& s : states) tau_max = std::max(tau_max, 2.0 * s.position_m.norm() / kSpeedOfLight_mps);
    pn_history = static_cast<std::size_t>(std::ceil(tau_max / ts_s)) + 1;
    if (pn_walk_.size() < ns + pn_history) pn_walk_.resize(ns + pn_history);
    const double step_sigma = std::sqrt(phase_noise_diffusion_rad2_per_s_ * ts_s);
    for (std::size_t i = 0; i < ns + pn_history; ++i) pn_walk_[i] = step_sigma * pn_rng.normal();
  }

  LaneRng noise_rng(chirp_key ^ kThermal);
  const float noise_sigma = static_cast<float>(std::sqrt(noise_power_counts2()));
  const float lo = static_cast<float>(-full_scale_counts_), hi = static_cast<float>(full_scale_counts_ - 1.0);
  const std::vector<Eigen::Vector3d>& txs = slot_tx_[slot];

  std::fill(acc_re_.begin(), acc_re_.end(), 0.0f);
  std::fill(acc_im_.begin(), acc_im_.end(), 0.0f);
  for (std::size_t i = 0; i < total; ++i) {
    const ScattererState& s = states[i];
    const double range = s.position_m.norm();
    if (range < kMinRange_m || s.rcs_m2 <= 0.0) continue;
    const Eigen::Vector3d u = s.position_m / range;
    const ScattererState& s0 = opt.range_migration ? s : frame_start_states_[i];
    const double range0 = std::max(s0.position_m.norm(), kMinRange_m);
    const Eigen::Vector3d u0 = s0.position_m / range0;
    const std::complex<double> gain = amplitude_counts(s.rcs_m2, range) * gains_[i] * std::polar(1.0, s.phase_rad);

    if (opt.phase_noise) {
      // Residual phase phi(t_n) - phi(t_n - tau) with tau = (q + f) Ts: q whole LO increments plus
      // the last fraction f of the increment before them, drawn from its Brownian bridge (mean
      // f * increment, variance D Ts f (1 - f)): exact in distribution for the Wiener model, the
      // bridge term drawn per scatterer. The array term of tau (< 1 ps) is neglected here.
      const double tau_steps = 2.0 * range / kSpeedOfLight_mps / ts_s;
      const std::size_t q = static_cast<std::size_t>(tau_steps);
      const double f = tau_steps - static_cast<double>(q);
      const double bridge_sigma = std::sqrt(phase_noise_diffusion_rad2_per_s_ * ts_s * f * (1.0 - f));
      // pn_walk_[j] is the LO increment ending at sample j - base (base >= q by construction).
      const std::size_t base = pn_history - 1;
      double window = 0.0;
      for (std::size_t j = base + 1 - q; j <= base; ++j) window += pn_walk_[j];
      for (std::size_t n = 0; n < ns; ++n) {
        if (n > 0) window += pn_walk_[base + n] - pn_walk_[base + n - q];
        const double dphi = window + f * pn_walk_[base + n - q] + bridge_sigma * pn_rng.normal();
        pn_re_[n] = static_cast<float>(std::cos(dphi));
        pn_im_[n] = static_cast<float>(std::sin(dphi));
      }
    }
    // Beat step w = exp(j 2 pi S tau / fs) = W_range * exp(-j 2 pi S (p.u) / (c fs)): one sincos for
    // the range part, a short series for the (tiny) antenna part.
    const double beat_range = opt.range_migration ? range : range0;
    const Eigen::Vector3d& beat_u = opt.range_migration ? u : u0;
    const std::complex<double> w_range = unit_phasor_cycles(slope_hz_per_s_ * 2.0 * beat_range / (kSpeedOfLight_mps * fs_hz_));
    const double beat_rad_per_m = -kTwoPi * slope_hz_per_s_ / (kSpeedOfLight_mps * fs_hz_);
    for (std::size_t r = 0; r < shape_.rx; ++r) {
      float* re = acc_re_.data() + r * ns;
      float* im = acc_im_.data() + r * ns;
      for (const Eigen::Vector3d& p_tx : txs) {
        const Eigen::Vector3d p = p_tx + rx_[r];
        const double tau = (2.0 * range - p.dot(u)) / kSpeedOfLight_mps;
        const std::complex<double> z0 = gain * unit_phasor_cycles(f_a_hz_ * tau);
        const std::complex<double> w = w_range * small_phasor(beat_rad_per_m * p.dot(beat_u));
#ifdef DRN_SYNTH_AVX2
        if (use_avx2_) {
          if (opt.phase_noise) {
            add_tone_avx2<true>(re, im, ns, z0, w, pn_re_.data(), pn_im_.data());
          } else {
            add_tone_avx2<false>(re, im, ns, z0, w);
          }
          continue;
        }
#endif
        if (opt.phase_noise) {
          add_tone<true>(re, im, ns, z0, w, pn_re_.data(), pn_im_.data());
        } else {
          add_tone<false>(re, im, ns, z0, w);
        }
      }
    }
  }

  for (std::size_t r = 0; r < shape_.rx; ++r) {
    float* re = acc_re_.data() + r * ns;
    float* im = acc_im_.data() + r * ns;
    if (opt.noise) {
#ifdef DRN_SYNTH_AVX2
      if (use_avx2_) {
        add_complex_noise_avx2(re, im, ns, noise_sigma, noise_rng);
      } else {
        add_complex_noise(re, im, ns, noise_sigma, noise_rng);
      }
#else
      add_complex_noise(re, im, ns, noise_sigma, noise_rng);
#endif
    }
    if (!complex_adc_) std::fill(im, im + ns, 0.0f);  // real ADC: real part only
    stats.clipped_samples += write_chirp(out.chirp(loop, slot, r).data(), re, im, ns, opt.quantization, lo, hi);
  }
}

std::vector<TargetTruth> ChirpTrainSynthesizer::frame_truth(const Scene& scene, std::size_t frame_index) const {
  return frame_truth_at(scene, static_cast<double>(frame_index) * frame_period_s_);
}

std::vector<TargetTruth> ChirpTrainSynthesizer::frame_truth_at(const Scene& scene, double t_frame_s) const {
  const double t_mid = t_frame_s + 0.5 * static_cast<double>(shape_.loops * shape_.slots) * tc_s_;
  const double integration = static_cast<double>(shape_.samples * shape_.loops * total_tx_slots_ * shape_.rx);
  std::vector<TargetTruth> truth;
  truth.reserve(scene.targets.size());
  std::vector<ScattererState> states;
  for (const Target& target : scene.targets) {
    TargetTruth t;
    t.name = target.name;
    t.time_s = t_mid;
    Eigen::Vector3d p = target.source->reference_position_at(t_mid);
    Eigen::Vector3d v = target.source->reference_velocity_at(t_mid);
    if (scene.radar_pose) {
      p = scene.radar_pose->to_array(p, t_mid);
      v = scene.radar_pose->velocity_to_array(v);
    }
    t.range_m = p.norm();
    if (t.range_m > 0.0) {
      t.radial_velocity_mps = p.dot(v) / t.range_m;
      t.azimuth_rad = std::atan2(p.x(), p.z());
      t.elevation_rad = std::asin(std::clamp(p.y() / t.range_m, -1.0, 1.0));
    }
    states.resize(target.source->scatterer_count());
    target.source->scatterers_at(t_mid, states);
    double signal_w = 0.0;
    for (const auto& s : states) {
      const Eigen::Vector3d ps = scene.radar_pose ? scene.radar_pose->to_array(s.position_m, t_mid) : s.position_m;
      if (ps.norm() >= kMinRange_m) signal_w += received_power_w(s.rcs_m2, ps.norm());
    }
    const double snr = signal_w / noise_power_w_;
    t.snr_per_sample_db = 10.0 * std::log10(snr);
    t.snr_integrated_db = 10.0 * std::log10(snr * integration);
    truth.push_back(t);
  }
  return truth;
}

}  // namespace drn
