#pragma once
// TDM-MIMO: the virtual array of a radar configuration, and compensation of the motion-induced
// phase of each TX slot.
//
// Virtual channel v = slot * num_rx + rx (the order of FrameCube and RangeDopplerCubeView) sits at
// (tx_h + rx_h, tx_v + rx_v) half-wavelengths, where tx is the one TX antenna of the slot's chirpCfg
// mask and rx the rx-th enabled receiver. SIGNAL-MODEL.md: an element at (h, v) sees the phase
//   -pi (h sin(az) cos(el) + v sin(el)),
// and slot m, transmitted m*Tc after slot 0 of its loop, carries the extra motion phase
//   +2 pi (2 v_r / lambda) m Tc      (receding target: phase grows).
// Compensation multiplies slot m's elements by exp(-j 2 pi (2 v_r / lambda) m Tc).
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "drn/data/frame_cube.hpp"
#include "drn/data/radar_config.hpp"

namespace drn {

struct VirtualElement {
  int slot = 0;       ///< TDM slot m
  int rx = 0;         ///< enabled-receiver index (0..num_rx-1)
  int tx_antenna = 0; ///< physical TX index in the geometry
  double h = 0.0;     ///< half-wavelengths
  double v = 0.0;     ///< half-wavelengths
};

struct VirtualArray {
  std::size_t num_slots = 0;
  std::size_t num_rx = 0;
  std::vector<VirtualElement> elements;  ///< index = virtual channel (slot * num_rx + rx)

  /// Azimuth ULA: the row (v value) with the most distinct h, its elements ordered by h, one per
  /// distinct h (the earliest slot wins when two virtual elements coincide). h are integers.
  double main_row_v = 0.0;
  std::vector<std::size_t> azimuth_channels;  ///< virtual channel indices, ordered by h
  std::vector<int> azimuth_h;                 ///< their integer positions (half-wavelengths), increasing
  /// Elevated row: elements with v = main_row_v + elevation_dv (the next row above with elements),
  /// ordered by h; empty if the array has a single row.
  double elevation_dv = 0.0;
  std::vector<std::size_t> elevation_channels;
  std::vector<int> elevation_h;
  /// Pairs of virtual channels at the same (h, v) from different slots (redundant elements).
  std::vector<std::pair<std::size_t, std::size_t>> overlaps;

  std::size_t size() const { return elements.size(); }
  /// Number of azimuth ULA positions max_h - min_h + 1 (gaps, if any, are zero-filled by estimators).
  std::size_t azimuth_aperture() const {
    return azimuth_h.empty() ? 0 : static_cast<std::size_t>(azimuth_h.back() - azimuth_h.front() + 1);
  }
};

/// Build the virtual array from RadarConfig::geometry, rx_mask and the chirpCfg TX mask of each slot.
/// Throws ConfigError if a slot transmits on no or several TX antennas at once (no single virtual
/// position), if the geometry lacks an enabled antenna, or if the azimuth positions are not integer
/// half-wavelengths.
VirtualArray make_virtual_array(const RadarConfig& radar);

/// Result of the velocity-ambiguity search of TdmCompensator::resolve().
struct TdmHypothesis {
  int alias = 0;              ///< k: true velocity = measured + k * 2 v_max
  double velocity_mps = 0.0;  ///< measured + k * 2 v_max
  double score = 0.0;         ///< coherence criterion of this hypothesis (higher is better)
  double runner_up_score = 0.0;  ///< best score among the other distinct hypotheses
  bool ambiguous = false;     ///< true when the array cannot tell the hypotheses apart (score ties)
};

/// Slot-phase compensation for one radar configuration. No allocation after construction; one
/// instance per thread (resolve() uses a scratch buffer).
class TdmCompensator {
 public:
  /// lambda and Tc from the radar configuration; the array from make_virtual_array(radar).
  TdmCompensator(const RadarConfig& radar, const VirtualArray& array);
  TdmCompensator(double wavelength_m, double chirp_period_s, const VirtualArray& array);

  /// Unambiguous velocity +- v_max = lambda / (4 M Tc).
  double max_velocity_mps() const { return max_velocity_mps_; }

  /// Multiply slot m's elements of `snapshot` (size = array.size(), virtual order) by
  /// exp(-j 2 pi (2 v / lambda) m Tc). `velocity_mps` is the (possibly de-aliased) radial velocity.
  void compensate(std::span<cf32> snapshot, double velocity_mps) const;
  /// Same, writing into `out` (may alias `in`).
  void compensate(std::span<const cf32> in, double velocity_mps, std::span<cf32> out) const;

  /// Velocity extension: among the M distinct hypotheses v + k 2 v_max (for each residue of k mod M
  /// the k with the smallest |v + k 2 v_max|; k = 0 first on ties), pick the one whose compensated
  /// snapshot is most coherent:
  ///  - if the array has overlapping elements (same position from two slots): sum over the pairs of
  ///    Re(x_a conj(x_b)) / (|x_a| |x_b|) - a correct hypothesis makes the pairs equal;
  ///  - else the peak of the zero-padded (8x) azimuth beam |sum_h x_h exp(j pi h u)|^2 over u,
  ///    normalised by the array energy; a wrong k puts a phase step 2 pi k m / M between the parts
  ///    of the ULA from different slots, which splits and lowers the beam.
  /// Limits: one dominant scatterer per range-Doppler cell; hypotheses congruent mod M are
  /// indistinguishable (extension at most M-fold); needs the azimuth row (or overlaps) to contain
  /// elements from at least two slots, otherwise `ambiguous` is set and k = 0 returned.
  /// Reliability (awr1843boost, TX0/TX2/TX1, one plane wave, random az in +-60 deg, el in +-15 deg,
  /// 3000 trials each; per-virtual-channel SNR of the range-Doppler cell): correct k in 64 % at 0 dB,
  /// 83 % at 3 dB, 96 % at 6 dB, 99.7 % at 10 dB, 100 % at >= 15 dB. Below ~10 dB per channel a
  /// caller should treat the extension as a guess (compare score with runner_up_score).
  /// On return `compensated` (size = array.size()) holds the snapshot compensated with the winner.
  TdmHypothesis resolve(std::span<const cf32> snapshot, double measured_velocity_mps,
                        std::span<cf32> compensated) const;

  const VirtualArray& array() const { return array_; }

 private:
  double hypothesis_score(std::span<const cf32> compensated) const;

  VirtualArray array_;
  double wavelength_m_;
  double chirp_period_s_;
  double max_velocity_mps_;
  mutable std::vector<cf32> scratch_;  // sized at construction; resolve() is not re-entrant
  std::size_t beam_grid_ = 0;          // u grid points of the beam criterion (8x zero padding)
  std::vector<cf32> steering_;         // [grid][azimuth element] exp(j pi h u_g), made once
};

}  // namespace drn
