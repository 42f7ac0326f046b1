#pragma once
// Chirp-train synthesizer: ADC frames of a TDM-MIMO FMCW radar seeing a Scene, in the signal
// model of SIGNAL-MODEL.md, exactly:
//
//   x[l, m, rx, n] = sum over scatterers, over the TX antennas of slot m of
//                    a * exp( j 2 pi ( f_a tau + S tau n / fs ) )  + noise,
//   tau = ( 2 R(t) - (p_tx + p_rx) . u(t) ) / c,   t = t_frame + (l M + m) Tc,
//
// with R(t) = |position(t)| and u(t) = position(t) / R(t) in the array frame (motion within one
// chirp ignored), f_a = f0 + S t_adc the carrier at the first ADC sample, antenna positions
// p = (h, v, 0) * lambda / 2 from the configuration's geometry (lambda of the band centre).
//
// Calibration (all powers are complex-sample powers, i.e. E|x|^2):
//   P_r     = P_t G_t G_r lambda^2 sigma / ((4 pi)^3 R^4 L_sys)   per TX antenna, at the RX port;
//             P_t = tx_power_dbm - profileCfg txOutPower backoff.
//   N       = k T0 F fs: a complex ADC sampling at fs sees the noise of the whole band
//             [-fs/2, fs/2) (the anti-alias filter passes it), so each complex sample carries the
//             noise of a bandwidth fs. Both are multiplied by the receiver gain G_rx (rx_gain_db).
//   counts  = sqrt(P_adc / P_fs) * 2^(bits-1): a complex tone of power P_fs (adc_full_scale_dbm)
//             at the ADC has magnitude 2^(bits-1) counts. Hence noise E|n|^2 = N G_rx K and signal
//             |a|^2 = P_r G_rx K with K = 2^(2 bits - 2) / P_fs counts^2 per watt, and the SNR per
//             complex sample in the cube is exactly P_r / (k T0 F fs) (the gain cancels).
//   Quantisation: I and Q rounded to the nearest integer and clipped to [-2^(bits-1), 2^(bits-1)-1]
//             (hardware.adc_bits, 16 by default: [-32768, 32767]); clipped samples are counted.
//   Real ADC (adcCfg output format 0): the real part of the complex model (signal and noise both
//             halve, so the SNR per sample is unchanged); the imaginary part is written as 0.
//
//   Phase noise (option): the LO phase is a Wiener process whose two-sided PSD D / (2 pi f)^2 equals
//             L(1 MHz) = phase_noise_dbc_per_hz, so D = 4 pi^2 (1 MHz)^2 L; an echo delayed by tau
//             keeps the residual phi(t) - phi(t - tau), variance D tau (range correlation), the same
//             on every channel (one LO).
//   Range migration off: the beat frequency uses R and u at the frame start; the carrier phase
//             always follows R(t).
//   Swerling 1: each scatterer's complex gain is drawn CN(0, 1) once per frame.
//
// Numerics: per chirp and tone a start phasor and a step phasor in double, then sixteen float
// lanes per real part following the three-term recurrence v_{p+1} = 2 cos(16 omega) v_p - v_{p-1}
// (steps of 16 samples), restarted from double in the middle of every 128-sample block: every
// sample is within 2e-6 of the amplitude of the formula (derived bound 1.67e-6; synthesizer.cpp). The double-precision setup of a chirp (carrier and beat phasors
// from a table and short series, the w^k product trees) is batched over all its tones (scatterer x
// RX x TX) and vectorised across them; each RX row then receives its tones block by block (on
// AVX-512 all of them in one pass over a block held in registers; same sums in the same order as
// one at a time). The recurrences, the float complex products
// and the noise's polynomials use fused multiply-adds. AVX-512 or AVX2 (+FMA) clones of the kernels are used when the
// CPU has them; they give bit-identical cubes to the baseline-ISA kernels (which call the correctly
// rounded fmaf), so a seed gives the same cube on every x86-64 CPU.
//
// Noise is generated from counter-seeded streams per (seed, frame key, chirp), so every frame and
// every chirp is reproducible on its own, whatever the order or threading of the calls.
#include <complex>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "drn/data/frame_cube.hpp"
#include "drn/data/radar_config.hpp"
#include "drn/dsp/scene.hpp"

namespace drn {

/// What happened while synthesizing one frame.
struct SynthesisStats {
  std::size_t clipped_samples = 0;  ///< complex samples whose I or Q hit the ADC range
};

/// Ground truth of one target at one frame (reference point, array frame, SIGNAL-MODEL.md angles).
struct TargetTruth {
  std::string name;
  double time_s = 0.0;              ///< middle of the frame's chirp train: t_frame + L M Tc / 2
  double range_m = 0.0;             ///< |position| of the reference point
  double radial_velocity_mps = 0.0; ///< d|position|/dt, positive receding
  double azimuth_rad = 0.0;         ///< atan2(h, b), positive towards +h
  double elevation_rad = 0.0;       ///< asin(v / R), positive towards +v
  /// Mean SNR of one complex sample from one TX (sum over the target's scatterers of P_r, mean RCS,
  /// at their ranges at time_s) over the thermal noise k T0 F fs.
  double snr_per_sample_db = 0.0;
  /// Expected SNR after ideal coherent integration over the whole frame (matched filter, no window:
  /// range FFT x Doppler FFT x all virtual channels), = snr_per_sample * Ns * L * sum_m(N_tx(m)) * N_rx.
  double snr_integrated_db = 0.0;
};

class ChirpTrainSynthesizer {
 public:
  /// kFastest uses AVX-512 or AVX2 kernels when the CPU has them; their output is bit-identical to
  /// the portable (baseline-ISA) kernels, which kPortable forces (for tests). kAvx2 forces the AVX2
  /// clone (portable when the CPU lacks AVX2), so that tests can compare all three on one machine.
  enum class KernelChoice { kFastest, kPortable, kAvx2 };

  /// Precomputes the per-slot TX positions, the RX positions and the calibration from `config`
  /// (its `hardware` included). Throws ConfigError if the geometry lacks an antenna of the masks.
  explicit ChirpTrainSynthesizer(const RadarConfig& config, KernelChoice kernels = KernelChoice::kFastest);

  const CubeShape& shape() const { return shape_; }

  /// Synthesizes frame `frame_index` (t_frame = frame_index * frame period) into `out` (reshaped to
  /// shape(); no heap allocation when `out` already has that shape and the scene's scatterer count
  /// does not grow). Values are ADC counts. Deterministic for (scene, frame_index, seed).
  SynthesisStats synthesize_frame(const Scene& scene, std::size_t frame_index, std::uint64_t seed,
                                  FrameCube& out);
  /// Same, at an arbitrary frame start time; `noise_key` selects the noise streams (frames with
  /// different keys have independent noise and Swerling draws).
  SynthesisStats synthesize_frame_at(const Scene& scene, double t_frame_s, std::uint64_t noise_key,
                                     std::uint64_t seed, FrameCube& out);

  /// Truth of every target of `scene` at frame `frame_index`, in scene order.
  std::vector<TargetTruth> frame_truth(const Scene& scene, std::size_t frame_index) const;
  std::vector<TargetTruth> frame_truth_at(const Scene& scene, double t_frame_s) const;

  // ---- calibration (what the cube shows), for tests and for CRLB users ----
  /// P_r (W) of one TX antenna's echo from a scatterer of `rcs_m2` at `range_m`, at the RX port.
  double received_power_w(double rcs_m2, double range_m) const;
  /// k T0 F fs (W), per complex sample, at the RX port.
  double thermal_noise_power_w() const { return noise_power_w_; }
  /// ADC counts^2 per watt at the RX port (receiver gain and full-scale mapping included).
  double counts2_per_watt() const { return counts2_per_watt_; }
  /// E|noise|^2 of one complex sample in counts^2 (before the real-ADC real part is taken).
  double noise_power_counts2() const { return noise_power_w_ * counts2_per_watt_; }
  /// Magnitude in counts of a noiseless sample of one scatterer via one TX antenna.
  double amplitude_counts(double rcs_m2, double range_m) const;
  double full_scale_counts() const { return full_scale_counts_; }

  // ---- geometry, array frame metres ----
  /// TX antennas of slot m (one entry per bit of slot_tx_mask(m), in bit order).
  const std::vector<Eigen::Vector3d>& slot_tx_positions_m(std::size_t slot) const { return slot_tx_[slot]; }
  /// Enabled RX channels in cube order (bits of rx_mask, ascending).
  const std::vector<Eigen::Vector3d>& rx_positions_m() const { return rx_; }

 private:
  void synthesize_chirp(const Scene& scene, std::size_t total_scatterers, std::size_t loop, std::size_t slot,
                        double t_s, std::uint64_t chirp_key, FrameCube& out, SynthesisStats& stats);

  CubeShape shape_;
  KernelChoice kernels_ = KernelChoice::kFastest;
  std::size_t padded_samples_ = 0;  ///< samples rounded up to whole 32-sample tone steps (scratch rows)
  bool complex_adc_ = true;
  double f_a_hz_ = 0, slope_hz_per_s_ = 0, fs_hz_ = 0, tc_s_ = 0, lambda_m_ = 0, frame_period_s_ = 0;
  double tx_power_w_ = 0, gain_factor_ = 0;  ///< P_t G_t G_r lambda^2 / ((4 pi)^3 L_sys)
  double noise_power_w_ = 0, counts2_per_watt_ = 0, full_scale_counts_ = 0;
  double phase_noise_diffusion_rad2_per_s_ = 0;  ///< D of the Wiener LO phase: var(phi(t+T)-phi(t)) = D T
  std::vector<std::vector<Eigen::Vector3d>> slot_tx_;
  std::vector<std::vector<Eigen::Vector3d>> slot_pairs_;  ///< per slot, p_tx + p_rx in (rx, tx) order
  std::vector<Eigen::Vector3d> rx_;
  std::size_t total_tx_slots_ = 0;  ///< sum over slots of the TX count

  // scratch, sized at construction (and when a scene has more scatterers than before)
  std::vector<ScattererState> states_;              ///< at the chirp's time
  std::vector<ScattererState> frame_start_states_;  ///< at t_frame (range migration off)
  std::vector<std::complex<double>> gains_;  ///< per scatterer complex gain of this frame (Swerling)
  AlignedVector<float> acc_re_, acc_im_;     ///< one chirp of every RX channel, planar [rx][sample]
  AlignedVector<float> pn_re_, pn_im_;       ///< phase-noise factor of one scatterer along the chirp
  std::vector<double> pn_walk_;              ///< LO phase increments of one chirp
  /// Per-chirp tone setup, batched over the chirp's tones (scatterer, rx, tx order) so that the
  /// double-precision phasors vectorise; grown with the scene, never per frame in a steady scene.
  struct ToneScratch {
    // per scatterer that contributes (range >= 1 mm, RCS > 0), in scene order
    std::vector<std::size_t> index;             ///< into the scene's scatterers
    std::vector<double> phase_rad;              ///< per scene scatterer: reflection phase of the cached phasor
    std::vector<std::complex<double>> phase_phasor;  ///< exp(j phase_rad)
    std::vector<double> range_m, beat_cycles;   ///< R, S 2 R_beat / (c fs)
    std::vector<std::complex<double>> gain;     ///< complex amplitude (counts), Swerling and phase included
    std::vector<double> beat_re, beat_im;       ///< exp(j 2 pi beat_cycles)
    // per tone
    std::vector<double> carrier_cycles, antenna_rad;  ///< f_a tau;  -2 pi S (p.u_beat) / (c fs)
    std::vector<double> ph_re, ph_im, ant_re, ant_im;  ///< exp(j 2 pi f_a tau); exp(j antenna_rad)
    // per tone in row order (rx, scatterer, tx) from here on: each RX row's tones are contiguous
    std::vector<double> w_re, w_im;                    ///< beat step w of the tone
    std::vector<double> z0_re, z0_im;                  ///< first sample (planes)
    std::vector<std::complex<double>> w_block;         ///< w^128
    AlignedVector<float> wk_re, wk_im;          ///< w^k, k < 16, in float: 16 per tone
    AlignedVector<float> w16_w32;               ///< w^16 and w^32 in float (re, im, re, im) per tone
    AlignedVector<float> cheb_c;                ///< 2 Re(w^16) in float (three-term recurrence), per tone
    AlignedVector<float> z_blocks;              ///< float anchor of each 128-sample block: planes (block, re/im) of `tones`
    void reserve(std::size_t scatterers, std::size_t tones, std::size_t blocks);
  };
  ToneScratch tones_;
};

}  // namespace drn
