// Chirp-train synthesizer (synthesizer.hpp states the model and the calibration).
//
// Per chirp (loop l, slot m) the scatterer states are evaluated once at t(l, m). Thermal noise starts
// a planar float buffer of Ns samples per RX channel. The tones (every scatterer x RX x TX antenna of
// the slot) are then set up together: carrier phasor exp(j 2 pi f_a tau), beat step w and its
// recurrence steps (w^k, k < 16; w^16, w^32; w^128) and the float anchors of every 128-sample block
// for all of them in vectorised double-precision passes (ToneScratch), after which each RX row
// receives its tones by float phasor recurrences (a real three-term recurrence per part, restarted
// from the anchors every 128 samples): on AVX-512 all tones in one pass with the row block held in
// registers, one tone at a time through memory otherwise. The chirp is finally quantised and
// interleaved into the cube. Everything lives in buffers sized at construction or grown with the
// scene (never per frame in a steady scene).
// (Until 2026-12 the setup ran tone by tone, scalar, in one long latency chain: half the frame time.)
#include "drn/dsp/synthesizer.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <optional>
#include <type_traits>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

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

// ---- SIMD kernels ----------------------------------------------------------------------------
// The kernels work on kLanes = 16 logical lanes (a chirp row is cut into groups of 16 samples; the
// noise generator has 16 independent lanes). Each body is a template over the native vector type
// of an ISA (4, 8 or 16 floats, GCC/Clang vector extensions) and walks the 16 logical lanes as
// 16/W sub-vectors, doing per lane exactly the same IEEE operations whatever W. The bodies are
// instantiated three times: for the baseline ISA (SSE2 on x86-64, W = 4), and inside
// target("avx2") (W = 8) and target("avx512f") (W = 16) clones chosen at run time. With
// -ffp-contract=off for this file (no FMA contraction even where the target has FMA) the three
// give bit-identical cubes (tested). The vector types never cross a non-inlined call (kernels take
// pointers), so GCC's ABI notes for wide vectors in baseline-ISA code do not apply.
#pragma GCC diagnostic ignored "-Wpsabi"
constexpr std::size_t kLanes = 16;
template <std::size_t W>
struct Vec;  // (explicit specialisations: GCC drops vector_size on a dependent size)
#define DRN_VEC(W)                                                   \
  template <>                                                        \
  struct Vec<W> {                                                    \
    using F = float __attribute__((vector_size(4 * W)));             \
    using I = std::int32_t __attribute__((vector_size(4 * W)));      \
    using U = std::uint32_t __attribute__((vector_size(4 * W)));     \
  };
DRN_VEC(4)
DRN_VEC(8)
DRN_VEC(16)
#undef DRN_VEC
/// Double-precision vectors of the same width (W / 2 lanes), and half-width int32 vectors of as many lanes.
template <std::size_t W>
struct VecD;
#define DRN_VECD(W)                                                  \
  template <>                                                        \
  struct VecD<W> {                                                   \
    using D = double __attribute__((vector_size(4 * W)));            \
    using L = std::int64_t __attribute__((vector_size(4 * W)));      \
    using H = std::int32_t __attribute__((vector_size(2 * W)));      \
    using FH = float __attribute__((vector_size(2 * W)));            \
    using UL = std::uint64_t __attribute__((vector_size(4 * W)));    \
    using UH = std::uint32_t __attribute__((vector_size(2 * W)));    \
  };
DRN_VECD(4)
DRN_VECD(8)
DRN_VECD(16)
#undef DRN_VECD
#define DRN_INLINE __attribute__((always_inline)) inline
/// The kernels' lambdas are always inlined too: a lambda's operator() does not inherit the target
/// attribute of the clone it sits in, so out of line it is baseline-ISA code, and one that takes or
/// returns the wide vectors then exchanges them with the clone's code in the wrong registers
/// (-Wpsabi). Seen in a fused-pass experiment (2026-12-18): a row-pass lambda GCC left out of line
/// wrote three quarters of the AVX-512 and AVX2 cube as zeros (the bit-identity tests caught it).
#define DRN_INLINE_LAMBDA __attribute__((always_inline))
template <class V>
DRN_INLINE V loadv(const void* p) {
  V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <class V>
DRN_INLINE void storev(void* p, V v) {
  std::memcpy(p, &v, sizeof v);
}

/// Sixteen independent xoshiro128+ lanes (Blackman & Vigna); the state lives in memory between
/// kernel calls. Only the top 24 bits of each output are used (the low bits of the '+' scrambler
/// are weak). Seeded from a key by seed_lanes_body: lane k's words are the SplitMix64 outputs 2k
/// (a) and 2k + 1 (b) of the stream started at the key, s0 = low(a), s1 = high(a), s2 = low(b),
/// s3 = high(b) | 1 (never the all-zero state).
struct LaneRng {
  alignas(64) std::uint32_t s[4][kLanes];
};

/// LaneRng's state from `key`, W / 2 lanes at a time. SplitMix64's output i of the stream started
/// at key is mix(key + (i + 1) gamma) (the state is a counter), so the 32 outputs need no chain:
/// the same 64-bit operations as splitmix64() called 32 times one after the other, hence the same
/// bits, vectorised. (Until 2026-12-18 scalar: 32 dependent calls per chirp, ~3 % of the frame.)
/// The 64-bit products are vpmullq-free (AVX-512F lacks it; GCC composes them of 32-bit products).
template <std::size_t W>
DRN_INLINE void seed_lanes_body(std::uint64_t key, LaneRng& rng) {
  using UL = typename VecD<W>::UL;
  using UH = typename VecD<W>::UH;
  constexpr std::size_t WD = W / 2;
  auto mix = [](UL z) DRN_INLINE_LAMBDA {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  for (std::size_t k0 = 0; k0 < kLanes; k0 += WD) {
    UL ia, ib;
    for (std::size_t l = 0; l < WD; ++l) {
      ia[l] = 2 * (k0 + l) + 1;  // output 2k: the state after 2k + 1 increments
      ib[l] = 2 * (k0 + l) + 2;
    }
    const UL a = mix(key + ia * 0x9E3779B97F4A7C15ull), b = mix(key + ib * 0x9E3779B97F4A7C15ull);
    storev(rng.s[0] + k0, __builtin_convertvector(a, UH));
    storev(rng.s[1] + k0, __builtin_convertvector(a >> 32, UH));
    storev(rng.s[2] + k0, __builtin_convertvector(b, UH));
    storev(rng.s[3] + k0, __builtin_convertvector(b >> 32, UH) | 1u);
  }
}
template <class U>
DRN_INLINE U xoshiro_next(U& s0, U& s1, U& s2, U& s3) {
  const U result = s0 + s3;
  const U t = s1 << 9;
  s2 ^= s0;
  s3 ^= s1;
  s1 ^= s2;
  s0 ^= s3;
  s2 ^= t;
  s3 = (s3 << 11) | (s3 >> 21);
  return result;
}

/// a * b + c rounded once (IEEE fused multiply-add), lane by lane. Inside the AVX2 (+FMA) and
/// AVX-512 clones GCC emits one vfmadd per vector; the baseline-ISA clone calls fmaf per lane (the
/// correctly rounded libm function: slow where the CPU lacks FMA, but the same bits), so all three
/// clones keep giving bit-identical cubes.
#if defined(__x86_64__) || defined(__i386__)
__attribute__((target("avx512f"))) inline Vec<16>::F fma_avx512(Vec<16>::F a, Vec<16>::F b, Vec<16>::F c) {
  return (Vec<16>::F)_mm512_fmadd_ps((__m512)a, (__m512)b, (__m512)c);
}
__attribute__((target("avx512f"))) inline Vec<16>::F fms_avx512(Vec<16>::F a, Vec<16>::F b, Vec<16>::F c) {
  return (Vec<16>::F)_mm512_fmsub_ps((__m512)a, (__m512)b, (__m512)c);
}
__attribute__((target("avx2,fma"))) inline Vec<8>::F fma_avx2(Vec<8>::F a, Vec<8>::F b, Vec<8>::F c) {
  return (Vec<8>::F)_mm256_fmadd_ps((__m256)a, (__m256)b, (__m256)c);
}
__attribute__((target("avx2,fma"))) inline Vec<8>::F fms_avx2(Vec<8>::F a, Vec<8>::F b, Vec<8>::F c) {
  return (Vec<8>::F)_mm256_fmsub_ps((__m256)a, (__m256)b, (__m256)c);
}
#endif
template <class F>
DRN_INLINE F fma_v(F a, F b, F c) {
  // The wide clones by the intrinsic, one vfmadd whatever GCC's vectoriser makes of the lane loop:
  // with an operand broadcast from memory it once turned the loop into 16 scalar vfmaddss and lane
  // inserts (2026-12-18, a row-accumulator experiment: 3x slower).
#if defined(__x86_64__) || defined(__i386__)
  if constexpr (sizeof(F) == 64) {
    return fma_avx512(a, b, c);
  } else if constexpr (sizeof(F) == 32) {
    return fma_avx2(a, b, c);
  }
#endif
  F r;
  for (std::size_t k = 0; k < sizeof(F) / sizeof(float); ++k) r[k] = __builtin_fmaf(a[k], b[k], c[k]);
  return r;
}
/// a * b - c rounded once: the value of fma_v(a, b, -c) (the negation is exact), without the
/// separate negation the intrinsic form of fma_v would keep.
template <class F>
DRN_INLINE F fms_v(F a, F b, F c) {
#if defined(__x86_64__) || defined(__i386__)
  if constexpr (sizeof(F) == 64) {
    return fms_avx512(a, b, c);
  } else if constexpr (sizeof(F) == 32) {
    return fms_avx2(a, b, c);
  }
#endif
  return fma_v(a, b, -c);
}
/// A vector with every lane *x, broadcast from memory. Through the integer bits: I{} + bits is the
/// identity, which GCC folds to a plain broadcast, where the float F{} + x is not (0 + (-0) = +0)
/// and costs an addition on the way. (The kernels used F{} + x until 2026-12-18: the same lanes
/// except for x = -0, which none of the values broadcast here takes.)
template <class F>
DRN_INLINE F splat(const float* x) {
  using I = typename Vec<sizeof(F) / sizeof(float)>::I;
  std::int32_t bits;
  std::memcpy(&bits, x, sizeof bits);
  return (F)(I{} + bits);
}

/// ln m for the mantissa m in [m_lo, 2 m_lo), m_lo = 0x3F3504F4 the float just above sqrt(1/2), by
/// a table of 32 intervals: interval j holds the m whose bits are m_lo + j 2^18 .. m_lo + (j + 1)
/// 2^18 - 1 (the top five bits of m's offset from m_lo). kLnInv[j] is 1 / c_j rounded to float,
/// c_j the midpoint of the interval (c_18 = 1: the interval holding m = 1); kLnC[j] is ln C_j
/// rounded to float for C_j = 1 / kLnInv[j] exactly (computed in double), so that
/// ln m = ln C_j + ln(1 + r) exactly with r = m kLnInv[j] - 1 (one FMA, rounded once), |r| <= 0.0153
/// on every interval (r = m - 1 exact on interval 18, where ln C = 0: full relative accuracy near
/// u1 = 1). Generated once by a 20-line program (double, then rounded to float), listed as hex.
alignas(64) constexpr float kLnInv[32] = {
    0x1.661516p+0,  0x1.5e6c74p+0, 0x1.5715fp+0,   0x1.500c78p+0,  0x1.494b6cp+0,  0x1.42ce82p+0,  0x1.3c91c8p+0,
    0x1.369196p+0,  0x1.30ca8cp+0, 0x1.2b3986p+0,  0x1.25dbap+0,   0x1.20ae24p+0,  0x1.1bae9p+0,   0x1.16da88p+0,
    0x1.122fep+0,   0x1.0dac8cp+0, 0x1.094ea2p+0,  0x1.05145ap+0,  0x1p+0,         0x1.f43372p-1,  0x1.e561ep-1,
    0x1.d76a9ap-1,  0x1.ca3b52p-1, 0x1.bdc3b6p-1,  0x1.b1f52ap-1,  0x1.a6c29ap-1,  0x1.9c204p-1,   0x1.92037ep-1,
    0x1.8862bcp-1,  0x1.7f3548p-1, 0x1.767336p-1,  0x1.6e1556p-1};
alignas(64) constexpr float kLnC[32] = {
    -0x1.57a3cp-2,  -0x1.418024p-2, -0x1.2bd48p-2,  -0x1.169bcap-2, -0x1.01d168p-2, -0x1.dae1e4p-3, -0x1.b2ec8ap-3,
    -0x1.8bbaf4p-3, -0x1.6545c8p-3, -0x1.3f8606p-3, -0x1.1a753ap-3, -0x1.ec1a36p-4, -0x1.a48fa2p-4, -0x1.5e3f52p-4,
    -0x1.191edep-4, -0x1.aa4848p-5, -0x1.248afcp-5, -0x1.41e79ep-6, 0x0p+0,         0x1.7dfce6p-6,  0x1.b55a38p-5,
    0x1.52425cp-4,  0x1.c6731ep-4,  0x1.1bb7a2p-3,  0x1.52b182p-3,  0x1.883b6ep-3,  0x1.bc682ap-3,  0x1.ef4914p-3,
    0x1.10771ep-2,  0x1.28b346p-2,  0x1.406002p-2,  0x1.5783c6p-2};

#if defined(__x86_64__) || defined(__i386__)
// table[j & 31] per lane by register permutes (data movement only: the same values as the scalar
// lookup of the baseline clone); inlined into the clone of the same ISA.
__attribute__((target("avx512f"))) inline Vec<16>::F lookup32_avx512(const float* table, Vec<16>::I j) {
  return (Vec<16>::F)_mm512_permutex2var_ps(_mm512_load_ps(table), (__m512i)j, _mm512_load_ps(table + 16));
}
__attribute__((target("avx2"))) inline Vec<8>::F lookup32_avx2(const float* table, Vec<8>::I j) {
  const __m256i idx = (__m256i)j;
  const __m256 p0 = _mm256_permutevar8x32_ps(_mm256_load_ps(table), idx);
  const __m256 p1 = _mm256_permutevar8x32_ps(_mm256_load_ps(table + 8), idx);
  const __m256 p2 = _mm256_permutevar8x32_ps(_mm256_load_ps(table + 16), idx);
  const __m256 p3 = _mm256_permutevar8x32_ps(_mm256_load_ps(table + 24), idx);
  const __m256 bit3 = _mm256_castsi256_ps(_mm256_slli_epi32(idx, 28));  // sign bit = bit 3 of j
  const __m256 bit4 = _mm256_castsi256_ps(_mm256_slli_epi32(idx, 27));  // sign bit = bit 4 of j
  return (Vec<8>::F)_mm256_blendv_ps(_mm256_blendv_ps(p0, p1, bit3), _mm256_blendv_ps(p2, p3, bit3), bit4);
}
#endif
template <class F, class I>
DRN_INLINE F lookup32(const float* table, I j) {
#if defined(__x86_64__) || defined(__i386__)
  if constexpr (sizeof(F) == 64) {
    return lookup32_avx512(table, j);
  } else if constexpr (sizeof(F) == 32) {
    return lookup32_avx2(table, j);
  }
#endif
  F out;
  for (std::size_t k = 0; k < sizeof(F) / sizeof(float); ++k) out[k] = table[j[k] & 31];
  return out;
}

/// The constant of box_muller for one noise level (the same scalar operation in every clone).
struct NoiseCoeffs {
  float minus_s2;  ///< -sigma^2
  explicit NoiseCoeffs(float sigma) : minus_s2(-(sigma * sigma)) {}
};

/// Complex circular Gaussian noise with E|z|^2 = sigma^2 from two 24-bit draws per lane.
/// Box-Muller: z = sqrt(-sigma^2 ln u1) exp(j theta), with u1 = (k + 1) 2^-24 in (0, 1] (k the top
/// 24 bits of the first draw) and theta = phi + q pi / 2: the quadrant q is the top two bits of the
/// second draw, phi = (pi / 2) k' 2^-22 - pi / 4 in [-pi/4, pi/4) from its next 22 bits k', so
/// theta is uniform on 2^24 points of the circle.
/// ln u1 = e ln 2 + ln m with the mantissa m folded into [sqrt(1/2), sqrt(2)), and
/// ln m = ln C_j + ln(1 + r) by the 32-interval table above (kLnInv, kLnC; two register permutes on
/// AVX-512), ln(1 + r) = r + r^2 (-1/2 + r/3 - r^2/4) (|r| <= 0.0153: truncation r^5/5 < 1.3e-8 of
/// ln(1 + r)); then one product by -sigma^2, so the square root gives the radius directly. Over all
/// 2^24 inputs the float radius is within 1.16e-7 relative of sqrt(-ln u1) in double, float
/// roundings included (the degree-8 polynomial before: 1.81e-7; both measured exhaustively with a
/// scalar model of these operations, 18 Dec 2026). Seven multiply-pipe operations and two permutes
/// instead of thirteen multiply-pipe operations.
/// -sigma^2 ln u1 >= 0 needs no clamp: for e = 0 (m <= 1), ln m <= 0 (interval 18: r = m - 1 <= 0;
/// below it ln m < -0.0117, far beyond the rounding), for e <= -1, |e ln 2| >= 0.69 exceeds
/// |ln m| <= 0.35 (and the model checked ln u1 <= 0 over all 2^24 inputs). No division.
/// cos phi = 1 + phi^2 C(phi^2), C of degree 2, and sin phi = phi + phi^3 S(phi^2), S of degree 2,
/// fitted the same way on [0, pi/4] (C to cos, S to sin(x)/x with the constant 1 fixed): within
/// 3.9e-8 (cos) and 4.3e-9 (sin) of the functions, the same order as the float rounding (and as the
/// Taylor series to phi^8 / phi^9 used before, one multiply-add more each).
/// The quadrant turn (c, s) -> (-s, c) -> (-c, -s) -> (s, -c) is a swap and two sign flips on the
/// bits (exact). Every polynomial step is a fused multiply-add. Branch-free. The radius is cut at
/// sqrt(24 ln 2) = 4.08 sigma (u1 >= 2^-24), probability 2^-24 per sample. (Until 2026-12-18 ln m
/// was t h(t), t = m - 1, h of degree 8 by Estrin's scheme with -sigma^2 in its coefficients; before
/// that h had degree 10, the Taylor series had one term more each and the mantissa fold took nine
/// integer operations instead of four: other bits. Before that the angle was theta = 4 phi with two
/// double-angle steps and the radius was scaled by sigma afterwards, and before that a
/// division-based atanh series for ln.)
template <class F, class I, class U>
DRN_INLINE void box_muller(U a, U b, const NoiseCoeffs& c, F& zr, F& zi) {
  // float(k + 1) is exact (k + 1 <= 2^24); its bits give e and m of u1 = (k + 1) 2^-24 directly.
  // The fold by one subtraction (as in musl's logf): bits - bits(m_lo), m_lo = 0x3F3504F4 the
  // float just above sqrt(1/2), has in its exponent field the exponent e of u1 = m 2^e with m in
  // [m_lo, 2 m_lo) and in its mantissa field the offset of m's bits from m_lo's. The 2^-24 of u1
  // is folded into the subtracted constant (24 << 23): e = ix >> 23 (arithmetic) directly.
  const F k1 = __builtin_convertvector((I)((a >> 8) + 1u), F);
  const I ix = (I)k1 - (0x3F3504F4 + (24 << 23));
  const I e = ix >> 23;
  const F m = (F)((ix & 0x007FFFFF) + 0x3F3504F4);
  const I j = (I)((U)ix >> 18);  // the interval: bits 4..0 (the permutes read only those)
  const F r = fma_v(m, lookup32<F>(kLnInv, j), F{} - 1.0f);
  const F r_sq = r * r;
  F ln_q = fma_v(r, F{} - 0.25f, F{} + 0.333333343f);
  ln_q = fma_v(r, ln_q, F{} - 0.5f);
  const F ln_m = fma_v(r_sq, ln_q, r);  // ln(1 + r)
  // ln u1 = e ln 2 + (ln C_j + ln(1 + r)): the two small terms first, the large e ln 2 added by
  // the FMA with one rounding.
  const F ln_u = fma_v(__builtin_convertvector(e, F), F{} + 0.693147181f, lookup32<F>(kLnC, j) + ln_m);
  const F r2 = ln_u * c.minus_s2;  // -sigma^2 ln u1
  F rad;
  for (std::size_t k = 0; k < sizeof(F) / sizeof(float); ++k) rad[k] = std::sqrt(r2[k]);  // sqrtps
  const F phi = fma_v(__builtin_convertvector((I)((b >> 8) & 0x003FFFFFu), F), F{} + 1.57079633f * 0x1.0p-22f,
                      F{} - 0.785398163f);
  const F p2 = phi * phi;
  F q = fma_v(p2, F{} - 0.000195172994f, F{} + 0.008332178f);
  q = fma_v(p2, q, F{} - 0.166666552f);
  const F sn = fma_v(phi * p2, q, phi);
  F cs = fma_v(p2, F{} - 0.00135978241f, F{} + 0.041656293f);
  cs = fma_v(p2, cs, F{} - 0.499998957f);
  cs = fma_v(p2, cs, F{} + 1.0f);
  // Quadrant q = (bit 31, bit 30) of b: bit 30 swaps cos and sin (by xor with their difference
  // where it is set), bit 31 flips the sign of the second part, bit 31 xor bit 30 that of the first.
  const U b1 = b << 1;
  const I swap = (I)b1 >> 31;
  const I ci = (I)cs, si = (I)sn;
  const I d = (ci ^ si) & swap;
  const I x = (ci ^ d) ^ (I)((b ^ b1) & 0x80000000u);
  const I y = (si ^ d) ^ (I)(b & 0x80000000u);
  zr = rad * (F)x;
  zi = rad * (F)y;
}

/// Writes noise samples to (re, im), which start the chirp's accumulation (no separate zeroing
/// pass). `padded` is a multiple of kLanes (the rows are padded; samples past Ns are discarded).
template <std::size_t W>
DRN_INLINE void fill_noise_body(float* re, float* im, std::size_t padded, float sigma, LaneRng& rng) {
  const NoiseCoeffs coeffs(sigma);
  using F = typename Vec<W>::F;
  using I = typename Vec<W>::I;
  using U = typename Vec<W>::U;
  constexpr std::size_t S = kLanes / W;
  U s0[S], s1[S], s2[S], s3[S];
  for (std::size_t j = 0; j < S; ++j) {
    s0[j] = loadv<U>(rng.s[0] + j * W);
    s1[j] = loadv<U>(rng.s[1] + j * W);
    s2[j] = loadv<U>(rng.s[2] + j * W);
    s3[j] = loadv<U>(rng.s[3] + j * W);
  }
  for (std::size_t n = 0; n < padded; n += kLanes) {
    #pragma GCC unroll 16
    for (std::size_t j = 0; j < S; ++j) {
      const U a = xoshiro_next(s0[j], s1[j], s2[j], s3[j]);
      const U b = xoshiro_next(s0[j], s1[j], s2[j], s3[j]);
      F zr, zi;
      box_muller<F, I, U>(a, b, coeffs, zr, zi);
      storev(re + n + j * W, zr);
      storev(im + n + j * W, zi);
    }
  }
  for (std::size_t j = 0; j < S; ++j) {
    storev(rng.s[0] + j * W, s0[j]);
    storev(rng.s[1] + j * W, s1[j]);
    storev(rng.s[2] + j * W, s2[j]);
    storev(rng.s[3] + j * W, s3[j]);
  }
}


/// The phase-noise path (add_tone_pn_body; the passes without phase noise use the three-term
/// recurrence of tone_block below): one tone z0 w^n, n = 0..padded-1, in two groups of sixteen lanes: A holds samples n..n+15,
/// B samples n+16..n+31 (independent recurrence chains, so that the multiply latency of one hides
/// behind the others), all stepping by w^32 in float. Every kBlock = 128 samples the lanes restart
/// from the double-precision recurrence z_{b+1} = z_b w^128: A = float(z_b) * float(w^k) (w^k,
/// k < 16, made in double once per tone), B = A * float(w^16). A sample is therefore at most
/// 1 (start) + 1 (B) + 3 (steps within the block) = 5 float complex products away from the
/// double-precision value, each adding ~2.5e-7 relative (the rounding of its float factor and of
/// the product): < 2e-6 of the amplitude, whatever Ns (measured in tests/dsp/test_synthesizer.cpp).
/// `padded` is a multiple of 2 * kLanes.
constexpr std::size_t kToneLanes = 2 * kLanes;
constexpr std::size_t kBlock = 128;
/// The tone setup of one chirp as the kernels read it (tone t: wk_re/wk_im + 16 t, w16_w32 + 4 t).
struct ToneView {
  const float* wk_re;
  const float* wk_im;
  const float* w16_w32;
  const std::complex<double>* w_block;
  const double* z0_re;       ///< first sample z0 (double), planes
  const double* z0_im;
  const float* cheb_c;       ///< 2 Re(w^16) per tone (float)
  /// Block b's anchor z_b w^{16 A} rounded to float (tone_block; made by tone_steps_body): the
  /// real parts in plane 2 b, the imaginary parts in plane 2 b + 1, planes of `stride` tones.
  const float* z_blocks;
  std::size_t stride;
};
/// One tone's steps as the kernels use them.
struct ToneSteps {
  const float* wr;
  const float* wi;
  float w16_re, w16_im, w32_re, w32_im;
  std::complex<double> w_block;
  DRN_INLINE ToneSteps(const ToneView& v, std::size_t t)
      : wr(v.wk_re + t * kLanes), wi(v.wk_im + t * kLanes), w16_re(v.w16_w32[4 * t]), w16_im(v.w16_w32[4 * t + 1]),
        w32_re(v.w16_w32[4 * t + 2]), w32_im(v.w16_w32[4 * t + 3]), w_block(v.w_block[t]) {}
};

/// (out_r, out_i) = (ar + j ai)(br + j bi) with two products and two fused multiply-adds (one
/// rounding fewer per part than four products and an addition; out may alias a). (Until 2026-12
/// without FMA.)
template <class F>
DRN_INLINE void cmul(F ar, F ai, F br, F bi, F& out_r, F& out_i) {
  const F re = fms_v(ar, br, ai * bi);
  const F im = fma_v(ar, bi, ai * br);
  out_r = re;
  out_i = im;
}

/// One tone with a phase-noise factor (pn_re, pn_im) per sample, from its precomputed steps.
template <std::size_t W>
DRN_INLINE void add_tone_pn_body(float* re, float* im, std::size_t padded, std::complex<double> z0,
                                 const ToneSteps& steps, const float* pn_re, const float* pn_im) {
  using F = typename Vec<W>::F;
  constexpr std::size_t S = kLanes / W;  // sub-vectors per group of 16 lanes
  const F step_re = F{} + steps.w32_re, step_im = F{} + steps.w32_im;
  const F h_re = F{} + steps.w16_re, h_im = F{} + steps.w16_im;
  std::complex<double> z_block = z0;
  for (std::size_t b0 = 0; b0 < padded; b0 += kBlock) {
    const float zr = static_cast<float>(z_block.real()), zi = static_cast<float>(z_block.imag());
    F xr[2 * S], xi[2 * S];  // [0, S): group A, [S, 2S): group B
    #pragma GCC unroll 16
    for (std::size_t j = 0; j < S; ++j) {
      const F k_re = loadv<F>(steps.wr + j * W), k_im = loadv<F>(steps.wi + j * W);
      cmul(F{} + zr, F{} + zi, k_re, k_im, xr[j], xi[j]);
      cmul(xr[j], xi[j], h_re, h_im, xr[S + j], xi[S + j]);
    }
    const std::size_t end = std::min(padded, b0 + kBlock);
    for (std::size_t n = b0; n < end; n += kToneLanes) {
      #pragma GCC unroll 16
      for (std::size_t j = 0; j < 2 * S; ++j) {
        const std::size_t m = n + j * W;
        const F p_r = loadv<F>(pn_re + m), p_i = loadv<F>(pn_im + m);
        F v_r, v_i;
        cmul(xr[j], xi[j], p_r, p_i, v_r, v_i);
        storev(re + m, loadv<F>(re + m) + v_r);
        storev(im + m, loadv<F>(im + m) + v_i);
        cmul(xr[j], xi[j], step_re, step_im, xr[j], xi[j]);
      }
    }
    z_block *= steps.w_block;
  }
}

/// The three-term recurrence of the tones without phase noise (add_tones_rows_body, the AVX-512
/// clone; add_tone_body, the others). Each tone within a block of 128 samples (eight vectors
/// v_0..v_7 of 16 lanes, v_p holding samples b + 16 p + k) follows the real three-term (Chebyshev)
/// recurrence v_{p+1} = c v_p - v_{p-1}, c = w^16 + w^-16 = 2 Re(w^16), which a tone z0 w^n with
/// |w| = 1 satisfies exactly (real and imaginary parts separately): one fused multiply-subtract per
/// real vector, against two products and two FMAs per complex vector for the step z *= w^32 (until
/// 2026-12-18). The block starts from an anchor in its middle, v_3 = float(z_b w^48) * float(w^k)
/// (z in double, stepped by w^128 from block to block) and v_4 = v_3 * float(w^16), and runs
/// forward to v_7 and backward (v_{p-1} = c v_p - v_{p+1}) to v_0: at most 4 steps from the anchor
/// instead of 7. The anchors float(z_b w^48) of every block are made in the set-up
/// (tone_steps_body, vectorised over tones: ToneView::z_blocks), with the same double operations
/// the kernels did per block until 2026-12-18 (same bits).
/// Error bound (u = 2^-24, first order, relative to the amplitude A; tests/dsp/test_synth_batched.cpp
/// checks it at beat frequencies that reach it): the anchor v_3 has error e_0 <= 4u (float z, float
/// w^k, the FMA complex product <= 2u); v_4 = w^16 v_3 + f with |f| <= 3u (float w^16 and the
/// product). Errors follow the same linear recurrence, e_k = U_{k-1}(c/2) e_1 - U_{k-2}(c/2) e_0 +
/// sum_j U_{k-1-j}(c/2) g_j with U the Chebyshev polynomials of the second kind, |U_n| <= n + 1; the
/// part (e_0, w^16 e_0) propagates as e_0 w^{16k} (no growth), f grows at most by U_{k-1} <= k, and
/// each step injects g_j = (c_f - c) v_j + rounding with |c_f - c| <= u (|c| < 2) and the FMA's
/// rounding <= u: |e_k| <= 4u + 3u k + 2u k (k - 1) / 2, for k = 4 (v_7) 28u = 1.67e-6 < 2e-6;
/// backward, m = 3 steps (v_0), 4u + 3u m + u m (m + 1) = 25u. (A forward run from v_0 to v_7 would
/// be 4u + 21u + 42u = 67u = 4e-6: the anchor is in the middle for this reason.) The worst case is
/// near c = +-2 (16 omega near 0 or pi, beat frequencies near multiples of fs / 32), where the
/// U_n reach n + 1. A partial last block (32, 64 or 96 samples: rows are padded to 32) is anchored
/// at v_{nv/2-1} the same way, from z_b w^48 times conj(w^{16(3-a)}) (|w| = 1: the inverse).
///
/// One tone of one block: its anchor pair, its forward and backward runs, each vector handed to
/// `add(p, j, re, im)` (vector p of the block, sub-vector j) in the order v_A, v_{A+1}, v_{A+2}..,
/// v_{A-1}, .., v_0. The same operations whichever kernel calls it.
template <std::size_t W, std::size_t NV, class Add>
DRN_INLINE void tone_block(const ToneView& view, std::size_t t, std::size_t blk, Add&& add) {
  using F = typename Vec<W>::F;
  constexpr std::size_t S = kLanes / W;
  constexpr std::size_t A = NV / 2 - 1;
  const F zr = splat<F>(view.z_blocks + 2 * blk * view.stride + t);
  const F zi = splat<F>(view.z_blocks + (2 * blk + 1) * view.stride + t);
  const float* wr = view.wk_re + t * kLanes;
  const float* wi = view.wk_im + t * kLanes;
  const F h_re = splat<F>(view.w16_w32 + 4 * t), h_im = splat<F>(view.w16_w32 + 4 * t + 1);
  const F cheb = splat<F>(view.cheb_c + t);
  F fr0[S], fi0[S], fr1[S], fi1[S];  // forward pair (v_{p-1}, v_p), from (v_A, v_{A+1})
  F br0[S], bi0[S], br1[S], bi1[S];  // backward pair (v_{p+1}, v_p), from (v_{A+1}, v_A)
  #pragma GCC unroll 16
  for (std::size_t j = 0; j < S; ++j) {
    const F k_re = loadv<F>(wr + j * W), k_im = loadv<F>(wi + j * W);
    cmul(zr, zi, k_re, k_im, fr0[j], fi0[j]);
    cmul(fr0[j], fi0[j], h_re, h_im, fr1[j], fi1[j]);
    add(A, j, fr0[j], fi0[j]);
    add(A + 1, j, fr1[j], fi1[j]);
    br0[j] = fr1[j];
    bi0[j] = fi1[j];
    br1[j] = fr0[j];
    bi1[j] = fi0[j];
  }
  // next = c cur - prev, then (prev, cur) = (cur, next), either way.
  #pragma GCC unroll 16
  for (std::size_t p = A + 2; p < NV; ++p) {
    #pragma GCC unroll 16
    for (std::size_t j = 0; j < S; ++j) {
      const F nr = fms_v(cheb, fr1[j], fr0[j]), ni = fms_v(cheb, fi1[j], fi0[j]);
      fr0[j] = fr1[j];
      fi0[j] = fi1[j];
      fr1[j] = nr;
      fi1[j] = ni;
      add(p, j, nr, ni);
    }
  }
  #pragma GCC unroll 16
  for (std::size_t q = 0; q < A; ++q) {
    #pragma GCC unroll 16
    for (std::size_t j = 0; j < S; ++j) {
      const F nr = fms_v(cheb, br1[j], br0[j]), ni = fms_v(cheb, bi1[j], bi0[j]);
      br0[j] = br1[j];
      bi0[j] = bi1[j];
      br1[j] = nr;
      bi1[j] = ni;
      add(A - 1 - q, j, nr, ni);
    }
  }
}

/// Calls block(b0, blk, NV) for each block of a row: whole 128-sample blocks, then a last one of
/// 96, 64 or 32 samples (padded is a multiple of 2 kLanes).
template <class Block>
DRN_INLINE void for_each_block(std::size_t padded, Block&& block) {
  std::size_t b0 = 0, blk = 0;
  for (; b0 + kBlock <= padded; b0 += kBlock, ++blk) block(b0, blk, std::integral_constant<std::size_t, 8>{});
  switch ((padded - b0) / kLanes) {
    case 6: block(b0, blk, std::integral_constant<std::size_t, 6>{}); break;
    case 4: block(b0, blk, std::integral_constant<std::size_t, 4>{}); break;
    case 2: block(b0, blk, std::integral_constant<std::size_t, 2>{}); break;
    default: break;
  }
}

/// All the tones first..first+count-1 of one row (AVX-512: 32 vector registers): block by block,
/// the block's 2 NV row vectors are held in 16 registers while the tones are added to them one after
/// the other (each tone's state: 8 registers and 5 broadcasts; the tone loop is not unrolled, the
/// out-of-order core overlaps consecutive tones). Every row vector receives its tones in tone order,
/// so the sums are the same as tone by tone: the same bits as add_tone_body. (Until 2026-12-18
/// AVX-512 ran add_tones_body with 4 + 3 tones in flight, 36 vectors of state for 32 registers,
/// the row loaded and stored per pass and the anchors made per tone and block in the kernel, with a
/// conversion and five additions of zero on each broadcast: add_tones took 164 us per frame of the
/// default scene, now 90 us, kernel harness, contended. Tried then and dropped: every tone's anchor
/// pair of the block written to a scratch by a first loop, the recurrences run from it by a second,
/// to shorten each tone's latency chain: no faster, 141 against 136 us.)
template <std::size_t W>
DRN_INLINE void add_tones_rows_body(float* re, float* im, std::size_t padded, const ToneView& view,
                                    std::size_t first, std::size_t count) {
  using F = typename Vec<W>::F;
  constexpr std::size_t S = kLanes / W;
  for_each_block(padded, [&](std::size_t b0, std::size_t blk, auto nv_c) DRN_INLINE_LAMBDA {
    constexpr std::size_t NV = decltype(nv_c)::value;
    F acc_r[NV][S], acc_i[NV][S];
    #pragma GCC unroll 16
    for (std::size_t p = 0; p < NV; ++p) {
      #pragma GCC unroll 16
      for (std::size_t j = 0; j < S; ++j) {
        acc_r[p][j] = loadv<F>(re + b0 + p * kLanes + j * W);
        acc_i[p][j] = loadv<F>(im + b0 + p * kLanes + j * W);
      }
    }
    for (std::size_t t = first; t < first + count; ++t) {
      tone_block<W, NV>(view, t, blk, [&](std::size_t p, std::size_t j, F vr, F vi) DRN_INLINE_LAMBDA {
        acc_r[p][j] = acc_r[p][j] + vr;
        acc_i[p][j] = acc_i[p][j] + vi;
      });
    }
    #pragma GCC unroll 16
    for (std::size_t p = 0; p < NV; ++p) {
      #pragma GCC unroll 16
      for (std::size_t j = 0; j < S; ++j) {
        storev(re + b0 + p * kLanes + j * W, acc_r[p][j]);
        storev(im + b0 + p * kLanes + j * W, acc_i[p][j]);
      }
    }
  });
}

/// One tone added to one row through memory (each row vector loaded, added to and stored once per
/// tone), for the clones with 16 vector registers, where a block of row vectors does not fit.
/// The same values and sums as add_tones_rows_body. (Until 2026-12-18 two tones per pass, with
/// one load and store of the row per two tones.)
template <std::size_t W>
DRN_INLINE void add_tone_body(float* re, float* im, std::size_t padded, const ToneView& view, std::size_t t) {
  using F = typename Vec<W>::F;
  for_each_block(padded, [&](std::size_t b0, std::size_t blk, auto nv_c) DRN_INLINE_LAMBDA {
    constexpr std::size_t NV = decltype(nv_c)::value;
    tone_block<W, NV>(view, t, blk, [&](std::size_t p, std::size_t j, F vr, F vi) DRN_INLINE_LAMBDA {
      const std::size_t m = b0 + p * kLanes + j * W;
      storev(re + m, loadv<F>(re + m) + vr);
      storev(im + m, loadv<F>(im + m) + vi);
    });
  });
}

/// The tones first..first+count-1 of one row, in that order: on AVX-512 all in one pass
/// (add_tones_rows_body), otherwise one at a time. The same sums in the same order either way, so
/// the same bits.
template <std::size_t W>
DRN_INLINE void add_tones_list(float* re, float* im, std::size_t padded, const ToneView& view, std::size_t first,
                               std::size_t count) {
  if constexpr (W == 16) {
    add_tones_rows_body<W>(re, im, padded, view, first, count);
  } else {
    for (std::size_t t = first; t < first + count; ++t) add_tone_body<W>(re, im, padded, view, t);
  }
}

/// cos x and sin(x) / x from x^2 by their Taylor series to x^8 (Horner in x^2, products by the
/// reciprocal factorials: no division; until 2026-12 the nested form divided by 12, 30, ... per
/// term, seven divisions that bound the phasor kernels). For |x| <= 0.05 the truncation is below
/// 1e-17.
template <class D>
DRN_INLINE D small_cos(D x2) {
  return 1.0 + x2 * (-0.5 + x2 * (1.0 / 24 + x2 * (-1.0 / 720 + x2 * (1.0 / 40320))));
}
template <class D>
DRN_INLINE D small_sin_over_x(D x2) {
  return 1.0 + x2 * (-1.0 / 6 + x2 * (1.0 / 120 + x2 * (-1.0 / 5040 + x2 * (1.0 / 362880))));
}

/// exp(j 2 pi k / 256), k < 256, made once by std::polar (planar, for vector gathers).
struct PhasorTable {
  double re[256], im[256];
  PhasorTable() {
    for (std::size_t k = 0; k < 256; ++k) {
      const std::complex<double> p = std::polar(1.0, kTwoPi * static_cast<double>(k) / 256.0);
      re[k] = p.real();
      im[k] = p.imag();
    }
  }
};
const PhasorTable kPhasorTable;

/// exp(j 2 pi cycles[i]), i < n, to double precision, without a libm sincos: the whole cycles are
/// removed first (a phase of 10^5 cycles keeps its fraction to double precision), the fraction f in
/// [0, 1) is split as k/256 + r, exp(j 2 pi k/256) comes from the table and exp(j 2 pi r)
/// (|2 pi r| < 0.0246) from its Taylor series to x^9 (truncation < 1e-18). W / 2 elements at a
/// time, element-wise IEEE operations only, so that every ISA clone gives the same bits. The floor
/// is exact for |cycles| < 2^51 (ranges below 10^12 m); `cycles` and the outputs are readable and
/// writable up to n rounded up to a whole vector.
template <std::size_t W>
DRN_INLINE void unit_phasors_body(const double* cycles, std::size_t n, double* out_re, double* out_im) {
  using D = typename VecD<W>::D;
  using L = typename VecD<W>::L;
  using H = typename VecD<W>::H;
  constexpr std::size_t WD = W / 2;
  const PhasorTable& table = kPhasorTable;
  const L one_bits = (L)(D{} + 1.0);
  for (std::size_t i = 0; i < n; i += WD) {
    const D x_cycles = loadv<D>(cycles + i);
    // floor: round to the nearest integer by the 1.5 * 2^52 shift (exact below 2^51), then one less
    // where that went up (x - r < 0: its sign bit, spread by the arithmetic shift).
    const D r = (x_cycles + 0x1.8p52) - 0x1.8p52;
    const L up = (L)(x_cycles - r) >> 63;
    const D floor = r - (D)(up & one_bits);
    const D frac = x_cycles - floor;
    const D scaled = frac * 256.0;  // exact (power of two)
    const D capped = scaled < 255.5 ? scaled : D{} + 255.5;
    const H k = __builtin_convertvector(capped, H);  // truncation: min(int(scaled), 255)
    const D x = kTwoPi / 256.0 * (scaled - __builtin_convertvector(k, D));  // in [0, 2 pi / 256)
    const D x2 = x * x;
    const D c = small_cos(x2);
    const D s = x * small_sin_over_x(x2);
    D tr, ti;
    for (std::size_t l = 0; l < WD; ++l) {
      tr[l] = table.re[k[l]];
      ti[l] = table.im[k[l]];
    }
    storev(out_re + i, tr * c - ti * s);
    storev(out_im + i, tr * s + ti * c);
  }
}

/// exp(j x[i]) for |x| <= 0.05 rad by its Taylor series to x^8 (truncation |x|^9 / 9! < 6e-18), by
/// std::polar beyond: the antenna part of the beat-frequency step, S (p_tx + p_rx).u / (c fs)
/// cycles, is of order 1e-4 rad, so the step needs one table phasor per scatterer and chirp instead
/// of one per virtual channel. Same padding contract as unit_phasors_body.
template <std::size_t W>
DRN_INLINE void small_phasors_body(const double* x_rad, std::size_t n, double* out_re, double* out_im) {
  using D = typename VecD<W>::D;
  constexpr std::size_t WD = W / 2;
  D worst{};
  for (std::size_t i = 0; i < n; i += WD) {
    const D x = loadv<D>(x_rad + i);
    const D x2 = x * x;
    worst = worst > x2 ? worst : x2;
    storev(out_re + i, small_cos(x2));
    storev(out_im + i, x * small_sin_over_x(x2));
  }
  bool large = false;
  for (std::size_t l = 0; l < WD; ++l) large |= worst[l] > 0.05 * 0.05;
  if (!large) return;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::abs(x_rad[i]) <= 0.05) continue;
    const std::complex<double> p = std::polar(1.0, x_rad[i]);
    out_re[i] = p.real();
    out_im[i] = p.imag();
  }
}

/// The recurrence steps of tones t < n from their beat steps (w_re, w_im) and the block anchors
/// from their first samples (z0_re, z0_im), W / 2 tones at a time with the same operations per
/// tone (same bits). Rows of `padded` samples. Same padding contract (z_blocks: planes of `stride`).
template <std::size_t W>
DRN_INLINE void tone_steps_body(const double* w_re, const double* w_im, const double* z0_re, const double* z0_im,
                                std::size_t n, std::size_t padded, float* wk_re, float* wk_im, float* hw,
                                std::complex<double>* w_block, float* cheb_c, float* z_blocks, std::size_t stride) {
  using D = typename VecD<W>::D;
  using FH = typename VecD<W>::FH;
  constexpr std::size_t WD = W / 2;
  struct C {
    D re, im;
  };
  auto mul = [](const C& a, const C& b) DRN_INLINE_LAMBDA { return C{a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re}; };
  for (std::size_t t0 = 0; t0 < n; t0 += WD) {
    C p[kLanes];
    p[0] = C{D{} + 1.0, D{}};
    p[1] = C{loadv<D>(w_re + t0), loadv<D>(w_im + t0)};
    p[2] = mul(p[1], p[1]);
    p[3] = mul(p[2], p[1]);
    // w^4 and w^8 themselves, not their products with p[0] = 1 (two complex products of sixteen
    // per tone, whose results were the same values: x 1 - y 0 = x, x 0 + y 1 = y for finite x, y
    // other than a zero part; until 2026-12 computed).
    const C w4 = mul(p[2], p[2]);
    p[4] = w4;
    for (std::size_t k = 1; k < 4; ++k) p[4 + k] = mul(w4, p[k]);
    const C w8 = mul(w4, w4);
    p[8] = w8;
    for (std::size_t k = 1; k < 8; ++k) p[8 + k] = mul(w8, p[k]);
    const std::size_t m = std::min(WD, n - t0);
    if constexpr (WD == 8) {
      // Transpose (k, tone) -> (tone, k) in registers: two 8 x 8 float transposes per part (k < 8,
      // k >= 8) by in-lane unpacks, in-lane shuffles and 128-bit half swaps. Data movement only,
      // so the same bits. GCC's lowering of the buffer transpose below went through the stack: its
      // moves and shuffles took about 60 % of this kernel's samples (perf, AVX-512 clone); this
      // form takes 28 % less time for the whole kernel. One 8 x 8 block at a time (part, k half),
      // so that few vectors are live at once.
      auto transpose8 = [](const FH* r, FH* out) DRN_INLINE_LAMBDA {
        FH t[8], u[8];
        for (std::size_t q = 0; q < 4; ++q) {
          t[2 * q] = __builtin_shufflevector(r[2 * q], r[2 * q + 1], 0, 8, 1, 9, 4, 12, 5, 13);
          t[2 * q + 1] = __builtin_shufflevector(r[2 * q], r[2 * q + 1], 2, 10, 3, 11, 6, 14, 7, 15);
        }
        for (std::size_t q = 0; q < 2; ++q) {
          for (std::size_t h = 0; h < 2; ++h) {
            const FH& a = t[4 * q + h];
            const FH& b = t[4 * q + 2 + h];
            u[4 * q + 2 * h] = __builtin_shufflevector(a, b, 0, 1, 8, 9, 4, 5, 12, 13);
            u[4 * q + 2 * h + 1] = __builtin_shufflevector(a, b, 2, 3, 10, 11, 6, 7, 14, 15);
          }
        }
        // u[j] (j < 4) holds columns j and j + 4 of rows 0..3, u[4 + j] the same of rows 4..7.
        for (std::size_t j = 0; j < 4; ++j) {
          out[j] = __builtin_shufflevector(u[j], u[4 + j], 0, 1, 2, 3, 8, 9, 10, 11);
          out[j + 4] = __builtin_shufflevector(u[j], u[4 + j], 4, 5, 6, 7, 12, 13, 14, 15);
        }
      };
      for (std::size_t part = 0; part < 2; ++part) {
        float* dst = part == 0 ? wk_re : wk_im;
        for (std::size_t half = 0; half < 2; ++half) {
          FH rows[8], cols[8];
          for (std::size_t k = 0; k < 8; ++k)
            rows[k] = __builtin_convertvector(part == 0 ? p[8 * half + k].re : p[8 * half + k].im, FH);
          transpose8(rows, cols);
          // (All eight tones of the vector: the scratch is padded to whole vectors of 8 tones.)
          for (std::size_t l = 0; l < WD; ++l) storev(dst + (t0 + l) * kLanes + 8 * half, cols[l]);
        }
      }
    } else {
      // Transpose (k, tone) -> (tone, k) through a small buffer: whole-vector stores, scalar loads.
      alignas(64) float buf_re[kLanes][WD], buf_im[kLanes][WD];
      for (std::size_t k = 0; k < kLanes; ++k) {
        storev(buf_re[k], __builtin_convertvector(p[k].re, FH));
        storev(buf_im[k], __builtin_convertvector(p[k].im, FH));
      }
      for (std::size_t l = 0; l < m; ++l) {
        float* dr = wk_re + (t0 + l) * kLanes;
        float* di = wk_im + (t0 + l) * kLanes;
        for (std::size_t k = 0; k < kLanes; ++k) {
          dr[k] = buf_re[k][l];
          di[k] = buf_im[k][l];
        }
      }
    }
    const C w16 = mul(w8, w8), w32 = mul(w16, w16), w64 = mul(w32, w32), wb = mul(w64, w64);
    const FH h16r = __builtin_convertvector(w16.re, FH), h16i = __builtin_convertvector(w16.im, FH);
    const FH h32r = __builtin_convertvector(w32.re, FH), h32i = __builtin_convertvector(w32.im, FH);
    // The three-term recurrence's coefficient c = w^16 + w^-16 = 2 Re(w^16) (|w| = 1: w is a
    // product of unit phasors), rounded to float once.
    storev(cheb_c + t0, __builtin_convertvector(w16.re + w16.re, FH));
    // The anchors of the blocks (tone_block), in double, rounded to float once: z_0 w^48 for the
    // first, z_{b+1} w^48 = (z_b w^48) w^128 for the next whole blocks (the product (ac - bd,
    // ad + bc) of std::complex's operator*= with limited range), and for a last block of NV < 8
    // vectors z_b w^{16 A} = (z_b w^48) conj(w^{16 (3 - A)}), A = NV / 2 - 1. (Until 2026-12-18
    // the same products per tone and block inside the kernels.)
    {
      const C w48 = mul(w16, w32);
      C za = mul(C{loadv<D>(z0_re + t0), loadv<D>(z0_im + t0)}, w48);
      std::size_t b0 = 0, blk = 0;
      for (; b0 + kBlock <= padded; b0 += kBlock, ++blk) {
        storev(z_blocks + 2 * blk * stride + t0, __builtin_convertvector(za.re, FH));
        storev(z_blocks + (2 * blk + 1) * stride + t0, __builtin_convertvector(za.im, FH));
        za = mul(za, wb);
      }
      const std::size_t last_nv = (padded - b0) / kLanes;
      if (last_nv > 0) {
        const C& back = last_nv == 6 ? w16 : last_nv == 4 ? w32 : w48;  // w^{16 (3 - A)}
        const C z = mul(za, C{back.re, -back.im});
        storev(z_blocks + 2 * blk * stride + t0, __builtin_convertvector(z.re, FH));
        storev(z_blocks + (2 * blk + 1) * stride + t0, __builtin_convertvector(z.im, FH));
      }
    }
    if constexpr (WD == 8) {
      // (re16, im16, re32, im32) of tone l and (re, im) of w^128 by in-register interleaves and
      // whole-vector stores (the scratch is padded to whole vectors of 8 tones) rather than 48
      // lane extractions and scalar stores per 8 tones (until 2026-12). Data movement only.
      const FH a0 = __builtin_shufflevector(h16r, h16i, 0, 8, 1, 9, 4, 12, 5, 13);  // tones 0, 1, 4, 5
      const FH a1 = __builtin_shufflevector(h16r, h16i, 2, 10, 3, 11, 6, 14, 7, 15);  // tones 2, 3, 6, 7
      const FH b0 = __builtin_shufflevector(h32r, h32i, 0, 8, 1, 9, 4, 12, 5, 13);
      const FH b1 = __builtin_shufflevector(h32r, h32i, 2, 10, 3, 11, 6, 14, 7, 15);
      float* dst = hw + 4 * t0;
      storev(dst, __builtin_shufflevector(a0, b0, 0, 1, 8, 9, 2, 3, 10, 11));        // tones 0, 1
      storev(dst + 8, __builtin_shufflevector(a1, b1, 0, 1, 8, 9, 2, 3, 10, 11));    // tones 2, 3
      storev(dst + 16, __builtin_shufflevector(a0, b0, 4, 5, 12, 13, 6, 7, 14, 15)); // tones 4, 5
      storev(dst + 24, __builtin_shufflevector(a1, b1, 4, 5, 12, 13, 6, 7, 14, 15)); // tones 6, 7
      double* wb_out = reinterpret_cast<double*>(w_block + t0);  // std::complex<double>: (re, im)
      storev(wb_out, __builtin_shufflevector(wb.re, wb.im, 0, 8, 1, 9, 2, 10, 3, 11));
      storev(wb_out + 8, __builtin_shufflevector(wb.re, wb.im, 4, 12, 5, 13, 6, 14, 7, 15));
      continue;
    }
    for (std::size_t l = 0; l < m; ++l) {
      hw[4 * (t0 + l)] = h16r[l];
      hw[4 * (t0 + l) + 1] = h16i[l];
      hw[4 * (t0 + l) + 2] = h32r[l];
      hw[4 * (t0 + l) + 3] = h32i[l];
      w_block[t0 + l] = {wb.re[l], wb.im[l]};
    }
  }
}

#if defined(__x86_64__) || defined(__i386__)
// Non-temporal stores of one vector (write_chirp_body); inlined into the clone of the same ISA.
__attribute__((target("avx"))) inline void stream_store_avx(float* p, Vec<8>::F v) { _mm256_stream_ps(p, (__m256)v); }
__attribute__((target("avx512f"))) inline void stream_store_avx512(float* p, Vec<16>::F v) {
  _mm512_stream_ps(p, (__m512)v);
}
#endif

/// The ADC's rounding of one part: clamped to [lo, hi] (integers), then rounded to the nearest
/// integer, ties to even (the FPU's default mode, by the 1.5 * 2^23 trick: |x| < 2^22 after the
/// clamp). Clamping first gives the same value as rounding first and clamping after (lo and hi are
/// integers and rounding is monotonic); NaN stays NaN in both.
template <class F>
DRN_INLINE F adc_round(F x, float lo, float hi) {
  constexpr float kMagic = 12582912.0f;  // 1.5 * 2^23
  x = x < lo ? lo : x;
  x = x > hi ? hi : x;
  return (x + kMagic) - kMagic;  // not folded: no -ffast-math, no reassociation
}

/// adc_round for x already within [lo, hi] (the clamp is then the identity).
template <class F>
DRN_INLINE F adc_round(F x) {
  constexpr float kMagic = 12582912.0f;
  return (x + kMagic) - kMagic;
}

/// 1 when the ADC clips x: its rounding (after a pre-clip to [lo - 1, hi + 1]) leaves [lo, hi].
DRN_INLINE bool adc_clips(float x, float lo, float hi) {
  constexpr float kMagic = 12582912.0f;
  x = std::min(std::max(x, lo - 1.0f), hi + 1.0f);
  const float rounded = (x + kMagic) - kMagic;
  return rounded < lo || rounded > hi;
}

/// Writes (re, im) as interleaved complex samples to `dst` (`count` samples); with `quantise`, each
/// part rounded and clamped by adc_round. Returns the number of samples with I or Q clipped.
/// Whole vectors, then a scalar tail (the same operations in every ISA clone). Clipping is rare, so
/// the vector loop only keeps the row's largest and smallest part; only a row that reaches the
/// clipping thresholds (x >= hi + 1/2 or x < lo - 1/2, which round outside [lo, hi]) is counted
/// sample by sample by adc_clips. (Until 2026-12 every part was tested for clipping in the loop:
/// the same values and counts, twice the vector operations.)
template <std::size_t W>
DRN_INLINE std::size_t write_chirp_body(cf32* dst, const float* re, const float* im, std::size_t count,
                                        bool quantise, float lo, float hi) {
  using F = typename Vec<W>::F;
  float* out = reinterpret_cast<float*>(dst);  // std::complex<float> is layout-compatible with float[2]
  std::size_t n = 0;
  F top = F{} + lo, bottom = F{} + hi;  // running max and min of the parts (the row is never empty)
  // The cube (3 MB for the AWR1843 frame, more than L2) is written once and not read back here:
  // non-temporal stores skip reading each line in before it is overwritten (the write pass was
  // store-bound). Same values; a whole-vector-aligned row is required (rows of a multiple of 8
  // samples), else ordinary stores. synthesize_frame_at fences once at the end of the frame.
#if defined(__x86_64__) || defined(__i386__)
  const bool streaming = reinterpret_cast<std::uintptr_t>(out) % sizeof(F) == 0;
#else
  const bool streaming = false;
#endif
  auto put = [streaming](float* p, F v) DRN_INLINE_LAMBDA {
#if defined(__x86_64__) || defined(__i386__)
    if (streaming) {
      if constexpr (W == 4) {
        _mm_stream_ps(p, (__m128)v);
      } else if constexpr (W == 8) {
        stream_store_avx(p, v);
      } else {
        stream_store_avx512(p, v);
      }
      return;
    }
#endif
    storev(p, v);
  };
  // The row's extremes first (a read pass over the row, in L1): where every part lies in [lo, hi]
  // the clamp is the identity and the write pass only rounds (rows that clip are rare). Same values
  // as clamping every sample. (Until 2026-12-18 one pass did extremes, clamp and rounding.)
  if (quantise) {
    for (std::size_t k = 0; k + W <= count; k += W) {
      const F r = loadv<F>(re + k), i = loadv<F>(im + k);
      const F hi_part = r > i ? r : i, lo_part = r < i ? r : i;
      top = hi_part > top ? hi_part : top;  // (a NaN part never enters the extremes)
      bottom = lo_part < bottom ? lo_part : bottom;
    }
  }
  // The lanes' extremes by halving trees (depth log2 W, not a chain of W dependent max/min: ~50
  // cycles of latency per row until 2026-12-18). The lanes hold no NaN, so any order gives the same
  // value up to the sign of a zero, which the comparisons below do not see.
  float top_l[W], bottom_l[W];
  std::memcpy(top_l, &top, sizeof top);
  std::memcpy(bottom_l, &bottom, sizeof bottom);
  #pragma GCC unroll 16
  for (std::size_t w = W / 2; w >= 1; w /= 2) {
    #pragma GCC unroll 16
    for (std::size_t k = 0; k < w; ++k) {
      top_l[k] = std::max(top_l[k], top_l[k + w]);
      bottom_l[k] = std::min(bottom_l[k], bottom_l[k + w]);
    }
  }
  float top_s = std::max(lo, top_l[0]), bottom_s = std::min(hi, bottom_l[0]);
  const bool in_range = top_s <= hi && bottom_s >= lo;  // (vector part only; the tail clamps always)
  for (; n + W <= count; n += W) {
    F r = loadv<F>(re + n), i = loadv<F>(im + n);
    if (quantise) {
      if (in_range) {
        r = adc_round(r);
        i = adc_round(i);
      } else {
        r = adc_round(r, lo, hi);
        i = adc_round(i, lo, hi);
      }
    }
    if constexpr (W == 4) {
      put(out + 2 * n, __builtin_shufflevector(r, i, 0, 4, 1, 5));
      put(out + 2 * n + 4, __builtin_shufflevector(r, i, 2, 6, 3, 7));
    } else if constexpr (W == 8) {
      put(out + 2 * n, __builtin_shufflevector(r, i, 0, 8, 1, 9, 2, 10, 3, 11));
      put(out + 2 * n + 8, __builtin_shufflevector(r, i, 4, 12, 5, 13, 6, 14, 7, 15));
    } else {
      static_assert(W == 16);
      put(out + 2 * n, __builtin_shufflevector(r, i, 0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23));
      put(out + 2 * n + 16,
             __builtin_shufflevector(r, i, 8, 24, 9, 25, 10, 26, 11, 27, 12, 28, 13, 29, 14, 30, 15, 31));
    }
  }
  for (; n < count; ++n) {
    float r = re[n], i = im[n];
    if (quantise) {
      top_s = std::max({top_s, r, i});
      bottom_s = std::min({bottom_s, r, i});
      r = adc_round(r, lo, hi);
      i = adc_round(i, lo, hi);
    }
    out[2 * n] = r;
    out[2 * n + 1] = i;
  }
  std::size_t clipped = 0;
  if (quantise && (top_s >= hi + 0.5f || bottom_s < lo - 0.5f)) {
    for (std::size_t k = 0; k < count; ++k) clipped += adc_clips(re[k], lo, hi) || adc_clips(im[k], lo, hi);
  }
  return clipped;
}

/// The kernels of one ISA.
struct SynthKernels {
  void (*seed_lanes)(std::uint64_t, LaneRng&);
  void (*fill_noise)(float*, float*, std::size_t, float, LaneRng&);
  void (*unit_phasors)(const double*, std::size_t, double*, double*);
  void (*small_phasors)(const double*, std::size_t, double*, double*);
  void (*tone_steps)(const double*, const double*, const double*, const double*, std::size_t, std::size_t, float*,
                     float*, float*, std::complex<double>*, float*, float*, std::size_t);
  void (*add_tones)(float*, float*, std::size_t, const ToneView&, std::size_t, std::size_t);
  void (*add_tone_pn)(float*, float*, std::size_t, const ToneView&, std::size_t, const float*, const float*);
  std::size_t (*write_chirp)(cf32*, const float*, const float*, std::size_t, bool, float, float);
};

#define DRN_SYNTH_CLONE(suffix, attr, W)                                                                  \
  attr void seed_lanes_##suffix(std::uint64_t key, LaneRng& rng) { seed_lanes_body<W>(key, rng); }        \
  attr void fill_noise_##suffix(float* re, float* im, std::size_t padded, float sigma, LaneRng& rng) {    \
    fill_noise_body<W>(re, im, padded, sigma, rng);                                                       \
  }                                                                                                       \
  attr void unit_phasors_##suffix(const double* cycles, std::size_t n, double* re, double* im) {          \
    unit_phasors_body<W>(cycles, n, re, im);                                                              \
  }                                                                                                       \
  attr void small_phasors_##suffix(const double* x, std::size_t n, double* re, double* im) {              \
    small_phasors_body<W>(x, n, re, im);                                                                  \
  }                                                                                                       \
  attr void tone_steps_##suffix(const double* w_re, const double* w_im, const double* z0_re,              \
                                const double* z0_im, std::size_t n, std::size_t padded, float* wk_re,     \
                                float* wk_im, float* hw, std::complex<double>* w_block, float* cheb_c,    \
                                float* z_blocks, std::size_t stride) {                                    \
    tone_steps_body<W>(w_re, w_im, z0_re, z0_im, n, padded, wk_re, wk_im, hw, w_block, cheb_c, z_blocks,  \
                       stride);                                                                           \
  }                                                                                                       \
  attr void add_tones_##suffix(float* re, float* im, std::size_t padded, const ToneView& view,            \
                               std::size_t first, std::size_t n) {                                        \
    add_tones_list<W>(re, im, padded, view, first, n);                                                    \
  }                                                                                                       \
  attr void add_tone_pn_##suffix(float* re, float* im, std::size_t padded, const ToneView& view,          \
                                 std::size_t t, const float* pn_re, const float* pn_im) {                 \
    add_tone_pn_body<W>(re, im, padded, std::complex<double>(view.z0_re[t], view.z0_im[t]),               \
                        ToneSteps(view, t), pn_re, pn_im);                                                \
  }                                                                                                       \
  attr std::size_t write_chirp_##suffix(cf32* dst, const float* re, const float* im, std::size_t count,   \
                                        bool quantise, float lo, float hi) {                              \
    return write_chirp_body<W>(dst, re, im, count, quantise, lo, hi);                                     \
  }                                                                                                       \
  constexpr SynthKernels kKernels_##suffix{seed_lanes_##suffix,    fill_noise_##suffix,    unit_phasors_##suffix,                 \
                                           small_phasors_##suffix, tone_steps_##suffix,                   \
                                           add_tones_##suffix,     add_tone_pn_##suffix,                  \
                                           write_chirp_##suffix};

DRN_SYNTH_CLONE(portable, , 4)
#if defined(__x86_64__) || defined(__i386__)
#define DRN_SYNTH_X86_CLONES 1
DRN_SYNTH_CLONE(avx2, __attribute__((target("avx2,fma"))), 8)
DRN_SYNTH_CLONE(avx512, __attribute__((target("avx512f"))), 16)
#endif
#undef DRN_SYNTH_CLONE
// (-Wpsabi stays off to the end of the file: GCC reports it at the end of the translation unit.)

/// The kernel set of a KernelChoice on this CPU.
const SynthKernels& select_kernels(ChirpTrainSynthesizer::KernelChoice choice) {
  using K = ChirpTrainSynthesizer::KernelChoice;
#ifdef DRN_SYNTH_X86_CLONES
  if (choice == K::kFastest && __builtin_cpu_supports("avx512f")) return kKernels_avx512;
  if (choice != K::kPortable && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return kKernels_avx2;
#else
  (void)choice;
#endif
  return kKernels_portable;
}

Eigen::Vector3d antenna_m(double h_half_wl, double v_half_wl, double lambda_m) {
  return Eigen::Vector3d(h_half_wl * lambda_m / 2.0, v_half_wl * lambda_m / 2.0, 0.0);
}

}  // namespace

ChirpTrainSynthesizer::ChirpTrainSynthesizer(const RadarConfig& config, KernelChoice kernels) {
  kernels_ = kernels;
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
  // p_tx + p_rx of every (rx, tx) pair of each slot, once (the tone loop of synthesize_chirp added
  // them per tone and chirp until 2026-12-18: the same sums).
  slot_pairs_.resize(shape_.slots);
  for (std::size_t m = 0; m < shape_.slots; ++m) {
    for (const Eigen::Vector3d& p_rx : rx_) {
      for (const Eigen::Vector3d& p_tx : slot_tx_[m]) slot_pairs_[m].push_back(p_tx + p_rx);
    }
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

  // Rows padded to whole vectors: the kernels run over the padding, whose samples are discarded.
  padded_samples_ = (shape_.samples + kToneLanes - 1) / kToneLanes * kToneLanes;
  acc_re_.assign(shape_.rx * padded_samples_, 0.0f);
  acc_im_.assign(shape_.rx * padded_samples_, 0.0f);
  pn_re_.assign(padded_samples_, 1.0f);
  pn_im_.assign(padded_samples_, 0.0f);
}

void ChirpTrainSynthesizer::ToneScratch::reserve(std::size_t scatterers, std::size_t tones, std::size_t blocks) {
  // Whole vectors of 8 doubles: the batched kernels read and write past the last element.
  scatterers = (scatterers + 7) / 8 * 8;
  tones = (tones + 7) / 8 * 8;
  if (index.size() < scatterers) {  // grows only
    index.resize(scatterers);
    phase_rad.resize(scatterers, std::numeric_limits<double>::quiet_NaN());  // NaN: no phasor cached yet
    phase_phasor.resize(scatterers);
    range_m.resize(scatterers);
    beat_cycles.resize(scatterers);
    gain.resize(scatterers);
    beat_re.resize(scatterers);
    beat_im.resize(scatterers);
  }
  if (carrier_cycles.size() < tones) {
    carrier_cycles.resize(tones);
    antenna_rad.resize(tones);
    ph_re.resize(tones);
    ph_im.resize(tones);
    ant_re.resize(tones);
    ant_im.resize(tones);
    w_re.resize(tones);
    w_im.resize(tones);
    z0_re.resize(tones);
    z0_im.resize(tones);
    w_block.resize(tones);
    wk_re.resize(tones * kLanes);
    wk_im.resize(tones * kLanes);
    w16_w32.resize(tones * 4);
    cheb_c.resize(tones);
    z_blocks.resize(tones * 2 * blocks);
  }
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
#if defined(__x86_64__) || defined(__i386__)
  _mm_sfence();  // the cube's non-temporal stores (write_chirp) are visible before we return
#endif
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
  // (Seeded only when phase noise is on: four SplitMix64 steps per chirp otherwise wasted.)
  std::optional<Xoshiro256> pn_rng;
  if (opt.phase_noise) pn_rng.emplace(chirp_key ^ kPhaseNoise);
  const double ts_s = 1.0 / fs_hz_;
  if (opt.phase_noise) {
    double tau_max = 0.0;
    for (const auto& s : states) tau_max = std::max(tau_max, 2.0 * s.position_m.norm() / kSpeedOfLight_mps);
    pn_history = static_cast<std::size_t>(std::ceil(tau_max / ts_s)) + 1;
    if (pn_walk_.size() < ns + pn_history) pn_walk_.resize(ns + pn_history);
    const double step_sigma = std::sqrt(phase_noise_diffusion_rad2_per_s_ * ts_s);
    for (std::size_t i = 0; i < ns + pn_history; ++i) pn_walk_[i] = step_sigma * pn_rng->normal();
  }

  LaneRng noise_rng;
  const float noise_sigma = static_cast<float>(std::sqrt(noise_power_counts2()));
  const float lo = static_cast<float>(-full_scale_counts_), hi = static_cast<float>(full_scale_counts_ - 1.0);
  const std::vector<Eigen::Vector3d>& txs = slot_tx_[slot];
  const std::vector<Eigen::Vector3d>& pairs = slot_pairs_[slot];
  const SynthKernels& k = select_kernels(kernels_);
  const std::size_t pad = padded_samples_;

  // The accumulation of each row starts from the thermal noise (or zero), then every tone is added
  // (rows in order r = 0, 1, ..: the noise stream continues from one row to the next).
  if (opt.noise) k.seed_lanes(chirp_key ^ kThermal, noise_rng);
  auto start_row = [&](std::size_t r) {
    float* re = acc_re_.data() + r * pad;
    float* im = acc_im_.data() + r * pad;
    if (opt.noise) {
      k.fill_noise(re, im, pad, noise_sigma, noise_rng);
    } else {
      std::fill(re, re + pad, 0.0f);
      std::fill(im, im + pad, 0.0f);
    }
  };
  auto write_row = [&](std::size_t r) {
    float* re = acc_re_.data() + r * pad;
    float* im = acc_im_.data() + r * pad;
    if (!complex_adc_) std::fill(im, im + ns, 0.0f);  // real ADC: real part only
    stats.clipped_samples += k.write_chirp(out.chirp(loop, slot, r).data(), re, im, ns, opt.quantization, lo, hi);
  };
  // Tone setup, batched: per contributing scatterer its complex gain and range beat, per tone
  // (scatterer, rx, tx) its carrier phase f_a tau and antenna beat term; then the phasors of all of
  // them in two vectorised passes, and the recurrence steps of every tone.
  ToneScratch& ts = tones_;
  const std::size_t ntx = txs.size(), nrx = shape_.rx;
  const std::size_t tones_per_scatterer = nrx * ntx;
  ts.reserve(total, total * tones_per_scatterer, (pad + kBlock - 1) / kBlock);
  const double beat_rad_per_m = -kTwoPi * slope_hz_per_s_ / (kSpeedOfLight_mps * fs_hz_);
  // Scatterers in blocks of kSetupBlock, in two passes per block: first the per-scatterer
  // quantities (norm, directions, amplitude: chains of square roots and divisions, independent from
  // one scatterer to the next, so they overlap when not interleaved with the tone loop), then the
  // tones of the block. The same operations on the same values as one pass (same bits).
  constexpr std::size_t kSetupBlock = 16;
  Eigen::Vector3d block_u[kSetupBlock], block_beat_u[kSetupBlock];
  const double c_fs = kSpeedOfLight_mps * fs_hz_;
  const double carrier_cycles_per_m = f_a_hz_ / kSpeedOfLight_mps;
  const double beat_cycles_per_m = 2.0 * slope_hz_per_s_ / c_fs;
  // amplitude_counts(rcs, R) = sqrt(P_t G_t G_r lambda^2 rcs K / ((4 pi)^3 L)) / R^2, with the
  // constant factors multiplied once per chirp: one division and one square root per scatterer.
  const double gain_counts2 = gain_factor_ * counts2_per_watt_;
  std::size_t nsc = 0, ntone = 0;
  for (std::size_t i = 0; i < total;) {
    const std::size_t block_start = nsc;
    for (; i < total && nsc - block_start < kSetupBlock; ++i) {
      const ScattererState& s = states[i];
      const double range = s.position_m.norm();
      if (range < kMinRange_m || s.rcs_m2 <= 0.0) continue;
      const Eigen::Vector3d u = s.position_m * (1.0 / range);  // one division, not three
      // The beat step uses the state of this chirp (range migration) or of the frame start. With
      // migration the frame-start direction would be u itself (range >= kMinRange_m here), so it
      // is not recomputed (three divisions per scatterer and chirp saved; same values).
      double beat_range = range;
      block_beat_u[nsc - block_start] = u;
      if (!opt.range_migration) {
        const ScattererState& s0 = frame_start_states_[i];
        beat_range = std::max(s0.position_m.norm(), kMinRange_m);
        block_beat_u[nsc - block_start] = s0.position_m * (1.0 / beat_range);
      }
      block_u[nsc - block_start] = u;
      ts.index[nsc] = i;
      ts.range_m[nsc] = range;
      // exp(j phase): a libm sincos, so kept from the previous chirp while the phase is unchanged.
      if (!(ts.phase_rad[i] == s.phase_rad)) {
        ts.phase_rad[i] = s.phase_rad;
        ts.phase_phasor[i] = std::polar(1.0, s.phase_rad);
      }
      // amplitude_counts(rcs, range) written out (the out-of-line call spilled the loop's
      // registers; the same value to rounding), times the Swerling gain and exp(j phase).
      const double r2 = range * range;
      const double amplitude = std::sqrt(gain_counts2 * s.rcs_m2) / r2;
      ts.gain[nsc] = amplitude * gains_[i] * ts.phase_phasor[i];
      // Beat step w = exp(j 2 pi S tau / fs) = W_range * exp(-j 2 pi S (p.u) / (c fs)): one table
      // phasor for the range part, a short series for the (tiny) antenna part.
      ts.beat_cycles[nsc] = beat_cycles_per_m * beat_range;
      ++nsc;
    }
    for (std::size_t b = block_start; b < nsc; ++b) {
      const Eigen::Vector3d& u = block_u[b - block_start];
      const Eigen::Vector3d& beat_u = block_beat_u[b - block_start];
      const double two_range = 2.0 * ts.range_m[b];
      for (std::size_t r = 0; r < nrx; ++r) {
        for (std::size_t x = 0; x < ntx; ++x) {
          const Eigen::Vector3d& p = pairs[r * ntx + x];  // p_tx + p_rx
          const double p_dot_u = p.dot(u);
          // f_a tau = f_a (2 R - p.u) / c, by the product with f_a / c (no division per tone; the
          // rounding of f_a / c is 1e-16 relative: 3e-12 cycles at 3e4 cycles of delay).
          ts.carrier_cycles[ntone] = carrier_cycles_per_m * (two_range - p_dot_u);
          ts.antenna_rad[ntone] = beat_rad_per_m * (opt.range_migration ? p_dot_u : p.dot(beat_u));
          ++ntone;
        }
      }
    }
  }
  k.unit_phasors(ts.beat_cycles.data(), nsc, ts.beat_re.data(), ts.beat_im.data());
  k.unit_phasors(ts.carrier_cycles.data(), ntone, ts.ph_re.data(), ts.ph_im.data());
  k.small_phasors(ts.antenna_rad.data(), ntone, ts.ant_re.data(), ts.ant_im.data());
  // z0 = gain * carrier phasor, w = range beat * antenna phasor: the complex products written out
  // as (ac - bd, ad + bc), which is what std::complex's operator* computes for finite operands
  // (it only adds a NaN recovery path, which kept the loop scalar), so the same bits. From here on
  // the tones are in row order, (rx, scatterer, tx), so that each RX row's tones are contiguous:
  // tone (sc, r, x) of the phase passes above becomes r * row_tones + sc * ntx + x. (Element-wise
  // values: the order changes no bit.)
  const std::size_t row_tones = nsc * ntx;
  for (std::size_t sc = 0, t = 0; sc < nsc; ++sc) {
    const double g_re = ts.gain[sc].real(), g_im = ts.gain[sc].imag();
    const double b_re = ts.beat_re[sc], b_im = ts.beat_im[sc];
    for (std::size_t r = 0; r < nrx; ++r) {
      for (std::size_t x = 0; x < ntx; ++x, ++t) {
        const std::size_t row_t = r * row_tones + sc * ntx + x;
        const double c_re = ts.ph_re[t], c_im = ts.ph_im[t];
        ts.z0_re[row_t] = g_re * c_re - g_im * c_im;
        ts.z0_im[row_t] = g_re * c_im + g_im * c_re;
        const double a_re = ts.ant_re[t], a_im = ts.ant_im[t];
        ts.w_re[row_t] = b_re * a_re - b_im * a_im;
        ts.w_im[row_t] = b_re * a_im + b_im * a_re;
      }
    }
  }
  const std::size_t stride = ts.carrier_cycles.size();  // the tone capacity (reserve)
  k.tone_steps(ts.w_re.data(), ts.w_im.data(), ts.z0_re.data(), ts.z0_im.data(), ntone, pad, ts.wk_re.data(),
               ts.wk_im.data(), ts.w16_w32.data(), ts.w_block.data(), ts.cheb_c.data(), ts.z_blocks.data(), stride);
  const ToneView view{ts.wk_re.data(), ts.wk_im.data(), ts.w16_w32.data(), ts.w_block.data(), ts.z0_re.data(),
                      ts.z0_im.data(),  ts.cheb_c.data(), ts.z_blocks.data(),  stride};

  if (!opt.phase_noise) {
    // Row by row: noise, the row's tones in the order (scatterer, tx), quantisation and the cube
    // write. The same values as the three passes over all rows (until 2026-12-18); the row stays
    // in L1 and the cube's non-temporal stores (2 KB per row) leave between the rows' arithmetic
    // instead of in one 8 KB burst per chirp.
    for (std::size_t r = 0; r < nrx; ++r) {
      start_row(r);
      k.add_tones(acc_re_.data() + r * pad, acc_im_.data() + r * pad, pad, view, r * row_tones, row_tones);
      write_row(r);
    }
  } else {
    for (std::size_t r = 0; r < nrx; ++r) start_row(r);
    for (std::size_t sc = 0; sc < nsc; ++sc) {
      const double range = ts.range_m[sc];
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
        const double dphi = window + f * pn_walk_[base + n - q] + bridge_sigma * pn_rng->normal();
        pn_re_[n] = static_cast<float>(std::cos(dphi));
        pn_im_[n] = static_cast<float>(std::sin(dphi));
      }
      for (std::size_t r = 0; r < nrx; ++r) {
        for (std::size_t x = 0; x < ntx; ++x) {
          const std::size_t t = r * row_tones + sc * ntx + x;
          k.add_tone_pn(acc_re_.data() + r * pad, acc_im_.data() + r * pad, pad, view, t, pn_re_.data(),
                        pn_im_.data());
        }
      }
    }
    for (std::size_t r = 0; r < nrx; ++r) write_row(r);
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
