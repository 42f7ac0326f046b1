#pragma once
// Range FFT, static clutter removal, Doppler FFT and non-coherent integration of one frame.
//
// Plans (FFTW single precision, batched) and 64-byte aligned buffers are made once, at construction,
// from RangeDopplerConfig; run() only executes and never allocates (after the first call has sized
// the caller's RangeDopplerPower). One instance per thread: run() uses per-instance buffers.
//
// Scaling (unnormalised DFTs, FFTW convention, forward = exp(-j...)):
//   X[v][r][d] = sum_l sum_n wd[l] wr[n] (x[l][v][n] - clutter) exp(-j2pi (r n / Nr + d' l / Nd))
// with d' the signed Doppler bin. A point target of ADC amplitude a (LSB) exactly on a bin gives
// |X|^2 = a^2 (sum wr)^2 (sum wd)^2 per virtual channel; white noise of variance s2 per complex
// sample gives E|X|^2 = s2 (sum wr^2) (sum wd^2) (times (1 - 1/L) with clutter removal, which
// also removes the loop mean of the noise). See RangeDopplerGains.
#include <cstddef>
#include <memory>
#include <span>
#include <string>

#include "drn/data/frame_cube.hpp"
#include "drn/data/radar_config.hpp"
#include "drn/dsp/fftw_support.hpp"
#include "drn/dsp/range_doppler_map.hpp"
#include "drn/dsp/windows.hpp"

namespace drn {

struct RangeDopplerConfig {
  CubeShape shape;                  ///< input frame shape (loops, slots, rx, samples)
  bool complex_adc = true;          ///< false: real ADC (real part of the samples is used), range
                                    ///< bins are the positive half 0..range_fft_size/2-1
  std::size_t range_fft_size = 0;   ///< >= samples (zero padding); 0 = samples
  std::size_t doppler_fft_size = 0; ///< >= loops, even (zero padding); 0 = loops rounded up to even
  WindowSpec range_window{WindowKind::kHann};
  WindowSpec doppler_window{WindowKind::kHann};
  bool clutter_removal = false;     ///< subtract the mean over loops per (slot, rx, range bin)
  FftPlanRigor rigor = FftPlanRigor::kMeasure;
  /// Optional FFTW wisdom file (e.g. default_fftw_wisdom_cache_path()), used with kMeasure only:
  /// read before planning (once per process and path; a missing, unreadable or corrupt file is
  /// ignored), written back only when planning had to measure a transform it did not hold (a file
  /// that cannot be written is ignored too). kEstimate plans ignore it, so that they stay the
  /// same whatever a cache holds.
  std::string wisdom_file;
  /// The copy, transpose and power kernels around the FFTs: kFastest takes an AVX-512 clone where
  /// the CPU has it (chosen at run time; the build stays portable), kPortable the baseline-ISA
  /// code. Both give the same bits (same IEEE operations per element, no FMA contraction; tested).
  enum class Kernels { kFastest, kPortable };
  Kernels kernels = Kernels::kFastest;

  /// Shape, ADC kind and clutterRemoval from a validated radar configuration; windows Hann.
  static RangeDopplerConfig from_radar(const RadarConfig& radar);
};

/// Gains of the two windows, to calibrate powers and SNRs (see the header comment).
struct RangeDopplerGains {
  WindowGains range;    ///< of the range window (length samples)
  WindowGains doppler;  ///< of the Doppler window (length loops)
  /// |X|^2 of a unit-amplitude on-bin tone, per virtual channel: (sum wr)^2 (sum wd)^2.
  double coherent_power_gain = 0.0;
  /// E|X|^2 of unit-variance complex white noise, per virtual channel: sum wr^2 sum wd^2
  /// (times (1 - 1/loops) with clutter removal).
  double noise_power_gain = 0.0;
};

/// What planning did (for `drn process --timings` and the wisdom-cache tests).
struct FftPlanningReport {
  bool wisdom_loaded = false;       ///< wisdom_file was read (now or earlier in this process)
  bool measured = false;            ///< at least one transform was not in the wisdom and was measured
  bool wisdom_written = false;      ///< wisdom_file was (re)written after measuring
  double planning_s = 0.0;          ///< wall time of planning, import and export included
};

/// Read-only view of the complex range-Doppler cube of the last frame, kept for angle estimation.
/// Virtual channel v = slot * num_rx + rx (RadarConfig order). Layout [v][range][doppler_col], Doppler
/// fastest and fft-shifted exactly like RangeDopplerPower: column c holds signed Doppler bin
/// c - doppler_bins/2. Channel v starts at data + v * channel_stride (stride >= range_bins*doppler_bins,
/// padded for alignment). Not TDM-compensated (see tdm_mimo.hpp).
struct RangeDopplerCubeView {
  const cf32* data = nullptr;
  std::size_t virtual_channels = 0;
  std::size_t range_bins = 0;
  std::size_t doppler_bins = 0;
  std::size_t channel_stride = 0;

  cf32 at(std::size_t virt, std::size_t range, std::size_t doppler_col) const {
    return data[virt * channel_stride + range * doppler_bins + doppler_col];
  }
  /// The virtual-channel vector ("snapshot") of one cell; out.size() must equal virtual_channels.
  void snapshot(std::size_t range, std::size_t doppler_col, std::span<cf32> out) const {
    const cf32* p = data + range * doppler_bins + doppler_col;
    for (std::size_t v = 0; v < out.size(); ++v) out[v] = p[v * channel_stride];
  }
};

/// The range-Doppler stage. Create with make_range_doppler_processor().
class RangeDopplerProcessor {
 public:
  virtual ~RangeDopplerProcessor() = default;

  virtual const RangeDopplerConfig& config() const = 0;  ///< with the 0 defaults resolved
  virtual std::size_t range_bins() const = 0;     ///< range_fft_size (complex) or range_fft_size/2 (real)
  virtual std::size_t doppler_bins() const = 0;   ///< doppler_fft_size
  virtual std::size_t virtual_channels() const = 0;  ///< slots * rx
  virtual const RangeDopplerGains& gains() const = 0;
  virtual const FftPlanningReport& planning_report() const = 0;
  /// Instruction set of the kernels in use: "avx512f" or "baseline".
  virtual const char* kernel_isa() const = 0;

  /// Process one frame: range FFT, clutter removal, Doppler FFT, power = sum_v |X|^2 (shifted
  /// Doppler). Precondition: frame.shape() == config().shape (checked; throws InputError). `power` is
  /// resized to (range_bins, doppler_bins) (allocates only the first time). No heap allocation.
  virtual void run(const FrameCube& frame, RangeDopplerPower& power) = 0;

  /// The two halves of run(), exposed for per-stage benchmarks: range_stage then doppler_stage gives
  /// the same cube and power as run() (bit-identical). run() interleaves them per virtual channel so
  /// that one channel's range spectra stay in L2; the halves keep every channel's spectra, so each
  /// runs out of cache and their sum is slower than run().
  virtual void range_stage(const FrameCube& frame) = 0;
  virtual void doppler_stage(RangeDopplerPower& power) = 0;

  /// Complex cube of the last run() (valid until the next run() or destruction).
  virtual RangeDopplerCubeView cube() const = 0;
};

/// Validates the configuration (throws ConfigError naming the field and value) and plans.
/// Plan creation takes fftw_planner_mutex(); it may take seconds with FftPlanRigor::kMeasure.
std::unique_ptr<RangeDopplerProcessor> make_range_doppler_processor(const RangeDopplerConfig& config);

/// Range of a (fractional) range bin, metres: bin * c fs / (2 S Nr) (SIGNAL-MODEL.md).
double range_bin_to_m(const RadarConfig& radar, std::size_t range_fft_size, double bin);
/// Velocity of a (fractional) signed Doppler bin, m/s: bin * lambda / (2 Nd M Tc).
double doppler_bin_to_mps(const RadarConfig& radar, std::size_t doppler_fft_size, double signed_bin);

}  // namespace drn
