// Virtual array and TDM slot-phase compensation; see tdm_mimo.hpp.
#include "drn/dsp/tdm_mimo.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <map>
#include <numbers>
#include <string>

#include "drn/data/errors.hpp"

namespace drn {
namespace {

constexpr double kPi = std::numbers::pi;

bool is_integer(double x) { return std::abs(x - std::round(x)) < 1e-6; }

}  // namespace

VirtualArray make_virtual_array(const RadarConfig& radar) {
  const auto& g = radar.geometry;
  const std::string where = radar.source.empty() ? std::string("radar configuration") : radar.source;
  if (g.tx_h.size() != g.tx_v.size() || g.rx_h.size() != g.rx_v.size()) {
    throw ConfigError(where + ": antenna geometry has mismatched h/v position lists");
  }
  std::vector<int> rx_antennas;
  for (int b = 0; b < 32; ++b) {
    if (radar.rx_mask & (1u << b)) rx_antennas.push_back(b);
  }
  for (int b : rx_antennas) {
    if (static_cast<std::size_t>(b) >= g.rx_h.size()) {
      throw ConfigError(where + ": channelCfg rxMask enables RX" + std::to_string(b) + " but board '" + g.board +
                        "' has " + std::to_string(g.rx_h.size()) + " RX antennas");
    }
  }
  VirtualArray a;
  a.num_slots = static_cast<std::size_t>(radar.num_slots());
  a.num_rx = rx_antennas.size();
  for (int m = 0; m < radar.num_slots(); ++m) {
    const std::uint32_t mask = radar.slot_tx_mask(m);
    if (std::popcount(mask) != 1) {
      throw ConfigError(where + ": chirp slot " + std::to_string(m) + " has chirpCfg txMask " + std::to_string(mask) +
                        ", expected exactly one TX antenna per slot for TDM-MIMO angle estimation");
    }
    const int tx = std::countr_zero(mask);
    if (static_cast<std::size_t>(tx) >= g.tx_h.size()) {
      throw ConfigError(where + ": chirp slot " + std::to_string(m) + " uses TX" + std::to_string(tx) +
                        " but board '" + g.board + "' has " + std::to_string(g.tx_h.size()) + " TX antennas");
    }
    for (std::size_t r = 0; r < rx_antennas.size(); ++r) {
      const auto ra = static_cast<std::size_t>(rx_antennas[r]);
      a.elements.push_back(VirtualElement{m, static_cast<int>(r), tx, g.tx_h[static_cast<std::size_t>(tx)] + g.rx_h[ra],
                                          g.tx_v[static_cast<std::size_t>(tx)] + g.rx_v[ra]});
    }
  }
  // Rows: distinct v values (rounded to 1e-6) -> channels ordered by (h, slot).
  std::map<long long, std::vector<std::size_t>> rows;
  for (std::size_t i = 0; i < a.elements.size(); ++i) rows[std::llround(a.elements[i].v * 1e6)].push_back(i);
  auto distinct_h = [&](const std::vector<std::size_t>& ch, std::vector<std::size_t>& out_ch, std::vector<int>& out_h) {
    std::vector<std::size_t> sorted = ch;
    std::stable_sort(sorted.begin(), sorted.end(),
                     [&](std::size_t x, std::size_t y) { return a.elements[x].h < a.elements[y].h; });
    out_ch.clear();
    out_h.clear();
    for (std::size_t c : sorted) {
      const double h = a.elements[c].h;
      if (!is_integer(h)) {
        throw ConfigError(where + ": virtual element at h = " + std::to_string(h) +
                          " half-wavelengths; the angle estimators expect integer half-wavelength positions");
      }
      const int hi = static_cast<int>(std::lround(h));
      if (!out_h.empty() && out_h.back() == hi) continue;  // coincident element: earliest slot kept
      out_ch.push_back(c);
      out_h.push_back(hi);
    }
  };
  long long best_key = 0;
  std::size_t best_count = 0;
  for (const auto& [key, ch] : rows) {
    std::vector<std::size_t> c;
    std::vector<int> h;
    distinct_h(ch, c, h);
    if (c.size() > best_count) {  // map order: lowest v wins ties
      best_count = c.size();
      best_key = key;
    }
  }
  a.main_row_v = static_cast<double>(best_key) * 1e-6;
  distinct_h(rows[best_key], a.azimuth_channels, a.azimuth_h);
  auto above = rows.upper_bound(best_key);
  if (above != rows.end()) {
    a.elevation_dv = static_cast<double>(above->first - best_key) * 1e-6;
    distinct_h(above->second, a.elevation_channels, a.elevation_h);
  }
  for (std::size_t i = 0; i < a.elements.size(); ++i) {
    for (std::size_t j = i + 1; j < a.elements.size(); ++j) {
      const auto& ei = a.elements[i];
      const auto& ej = a.elements[j];
      if (ei.slot != ej.slot && std::abs(ei.h - ej.h) < 1e-6 && std::abs(ei.v - ej.v) < 1e-6) {
        a.overlaps.emplace_back(i, j);
      }
    }
  }
  return a;
}

TdmCompensator::TdmCompensator(const RadarConfig& radar, const VirtualArray& array)
    : TdmCompensator(radar.wavelength_m(), radar.chirp_period_s(), array) {}

TdmCompensator::TdmCompensator(double wavelength_m, double chirp_period_s, const VirtualArray& array)
    : array_(array), wavelength_m_(wavelength_m), chirp_period_s_(chirp_period_s) {
  if (!(wavelength_m > 0.0) || !(chirp_period_s > 0.0) || array.num_slots == 0) {
    throw ConfigError("TDM compensator: wavelength " + std::to_string(wavelength_m) + " m, chirp period " +
                      std::to_string(chirp_period_s) + " s, slots " + std::to_string(array.num_slots) +
                      "; expected positive values");
  }
  max_velocity_mps_ = wavelength_m_ / (4.0 * static_cast<double>(array_.num_slots) * chirp_period_s_);
  scratch_.resize(array_.size());
  const std::size_t n = array_.azimuth_channels.size();
  beam_grid_ = std::max<std::size_t>(8 * array_.azimuth_aperture(), 16);
  steering_.resize(beam_grid_ * n);
  for (std::size_t g = 0; g < beam_grid_; ++g) {
    const double u = 2.0 * (static_cast<double>(g) - static_cast<double>(beam_grid_) / 2.0) / static_cast<double>(beam_grid_);
    for (std::size_t e = 0; e < n; ++e) {
      const double ph = kPi * array_.azimuth_h[e] * u;
      steering_[g * n + e] = cf32(static_cast<float>(std::cos(ph)), static_cast<float>(std::sin(ph)));
    }
  }
}

void TdmCompensator::compensate(std::span<cf32> snapshot, double velocity_mps) const {
  compensate(snapshot, velocity_mps, snapshot);
}

void TdmCompensator::compensate(std::span<const cf32> in, double velocity_mps, std::span<cf32> out) const {
  // Phase step per slot: 2 pi (2 v / lambda) Tc (SIGNAL-MODEL.md: receding target, phase grows).
  const double step = 2.0 * kPi * 2.0 * velocity_mps / wavelength_m_ * chirp_period_s_;
  const std::size_t nrx = array_.num_rx;
  for (std::size_t m = 0; m < array_.num_slots; ++m) {
    const double ph = -step * static_cast<double>(m);
    const cf32 rot(static_cast<float>(std::cos(ph)), static_cast<float>(std::sin(ph)));
    for (std::size_t r = 0; r < nrx; ++r) out[m * nrx + r] = in[m * nrx + r] * rot;
  }
}

double TdmCompensator::hypothesis_score(std::span<const cf32> x) const {
  if (!array_.overlaps.empty()) {
    double s = 0.0;
    for (const auto& [i, j] : array_.overlaps) {
      const std::complex<double> a(x[i]), b(x[j]);
      const double den = std::abs(a) * std::abs(b);
      if (den > 0.0) s += std::real(a * std::conj(b)) / den;
    }
    return s / static_cast<double>(array_.overlaps.size());
  }
  // Peak of the 8x zero-padded beam, by direct evaluation on the precomputed steering table.
  const std::size_t n = array_.azimuth_channels.size();
  double energy = 0.0;
  for (std::size_t c : array_.azimuth_channels) energy += std::norm(std::complex<double>(x[c]));
  if (energy <= 0.0) return 0.0;
  double best = 0.0;
  for (std::size_t g = 0; g < beam_grid_; ++g) {
    const cf32* st = steering_.data() + g * n;
    cf32 b{};
    for (std::size_t e = 0; e < n; ++e) b += x[array_.azimuth_channels[e]] * st[e];
    best = std::max(best, static_cast<double>(std::norm(b)));
  }
  return best / (energy * static_cast<double>(n));  // 1 for a perfect plane wave
}

TdmHypothesis TdmCompensator::resolve(std::span<const cf32> snapshot, double measured_velocity_mps,
                                      std::span<cf32> compensated) const {
  const int m = static_cast<int>(array_.num_slots);
  const double span_mps = 2.0 * max_velocity_mps_;
  // Can the array tell hypotheses apart at all?
  bool multi_slot = !array_.overlaps.empty();
  if (!multi_slot) {
    for (std::size_t c : array_.azimuth_channels) {
      if (array_.elements[c].slot != array_.elements[array_.azimuth_channels.front()].slot) multi_slot = true;
    }
  }
  TdmHypothesis best;
  best.alias = 0;
  best.velocity_mps = measured_velocity_mps;
  if (m == 1 || !multi_slot) {
    compensate(snapshot, measured_velocity_mps, compensated);
    best.score = hypothesis_score(compensated);
    best.runner_up_score = best.score;
    best.ambiguous = (m > 1);
    return best;
  }
  bool have = false;
  double runner_up = -1e300;
  // One representative k per residue class mod M: the k with the smallest |v + k span|, k = 0 first.
  for (int r = 0; r < m; ++r) {
    int k_best = 0;
    double v_best = 1e300;
    for (int k = -m; k <= m; ++k) {
      if (((k % m) + m) % m != r) continue;
      const double vk = measured_velocity_mps + k * span_mps;
      if (std::abs(vk) < std::abs(v_best) - 1e-12 || (std::abs(std::abs(vk) - std::abs(v_best)) <= 1e-12 && std::abs(k) < std::abs(k_best))) {
        v_best = vk;
        k_best = k;
      }
    }
    compensate(snapshot, v_best, std::span<cf32>(scratch_));
    const double s = hypothesis_score(scratch_);
    if (!have || s > best.score) {
      if (have) runner_up = std::max(runner_up, best.score);
      best.alias = k_best;
      best.velocity_mps = v_best;
      best.score = s;
      std::copy(scratch_.begin(), scratch_.end(), compensated.begin());
      have = true;
    } else {
      runner_up = std::max(runner_up, s);
    }
  }
  best.runner_up_score = runner_up;
  best.ambiguous = std::abs(best.score - runner_up) <= 1e-9 * std::max(1.0, std::abs(best.score));
  return best;
}

}  // namespace drn
