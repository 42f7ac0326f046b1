// The per-frame chain (see frame_processor.hpp) and its multi-threaded driver.
#include "drn/detection/frame_processor.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstring>
#include <exception>
#include <limits>
#include <numbers>
#include <thread>

#include "drn/data/errors.hpp"
#include "drn/detection/peaks.hpp"

namespace drn {

FrameProcessor::FrameProcessor(const RadarConfig& radar, const ProcessingOptions& options)
    : radar_(radar), options_(options) {
  if (options.range_zero_pad < 1 || options.doppler_zero_pad < 1)
    throw ConfigError("zero padding factors must be >= 1 (range " + std::to_string(options.range_zero_pad) +
                      ", Doppler " + std::to_string(options.doppler_zero_pad) + ")");
  if (options.max_detections < 1) throw ConfigError("max_detections must be >= 1");
  const CubeShape shape = radar.cube_shape();
  RangeDopplerConfig rc = RangeDopplerConfig::from_radar(radar);
  rc.range_window = options.range_window;
  rc.doppler_window = options.doppler_window;
  rc.range_fft_size = shape.samples * options.range_zero_pad;
  rc.doppler_fft_size = (shape.loops + shape.loops % 2) * options.doppler_zero_pad;
  if (options.clutter_removal >= 0) rc.clutter_removal = options.clutter_removal == 1;
  rc.rigor = options.rigor;
  rc.wisdom_file = options.wisdom_file;
  rd_ = make_range_doppler_processor(rc);
  const std::size_t R = rd_->range_bins(), D = rd_->doppler_bins();
  power_.resize(R, D);

  CfarParams cp = options.cfar;
  cp.integrated_channels = static_cast<int>(rd_->virtual_channels());
  cfar_ = std::make_unique<CfarDetector>(cp, R, D);
  hits_.reserve(R * D);
  peaks_.reserve(R * D);
  mask_.assign(R * D, 0);

  array_ = make_virtual_array(radar);
  tdm_ = std::make_unique<TdmCompensator>(radar, array_);
  angle_ = std::make_unique<AngleFftEstimator>(array_, options.angle);
  snapshot_.resize(array_.size());
  compensated_.resize(array_.size());

  range_window_ = make_window(options.range_window, shape.samples);
  doppler_window_ = make_window(options.doppler_window, shape.loops);
  range_interp_ = std::make_unique<PeakInterpolator>(range_window_, rd_->config().range_fft_size);
  doppler_interp_ = std::make_unique<PeakInterpolator>(doppler_window_, rd_->config().doppler_fft_size);
  range_var_ = std::make_unique<InterpolatorVariance>(range_window_, rd_->config().range_fft_size);
  doppler_var_ = std::make_unique<InterpolatorVariance>(doppler_window_, rd_->config().doppler_fft_size);
  // The azimuth taper as AngleFftEstimator applies it: window over the aperture, sampled at each
  // element's position.
  const auto aw = make_window(options.angle.window, array_.azimuth_aperture());
  std::vector<float> element_w;
  std::vector<double> element_h;
  for (int h : array_.azimuth_h) {
    element_w.push_back(aw[static_cast<std::size_t>(h - array_.azimuth_h.front())]);
    element_h.push_back(h);
    main_row_mean_h_ += h;
  }
  main_row_mean_h_ /= std::max<std::size_t>(1, array_.azimuth_h.size());
  azimuth_moments_ = window_moments(element_w, element_h);
  for (int h : array_.elevation_h) elev_row_mean_h_ += h;
  if (!array_.elevation_h.empty()) elev_row_mean_h_ /= array_.elevation_h.size();

}

FrameProcessor::~FrameProcessor() = default;

double FrameProcessor::range_of_bin_m(double bin) const {
  return range_bin_to_m(radar_, rd_->config().range_fft_size, bin);
}
double FrameProcessor::velocity_of_bin_mps(double signed_bin) const {
  return doppler_bin_to_mps(radar_, rd_->config().doppler_fft_size, signed_bin);
}

namespace {

// Number of cells holding NaN or infinity (every exponent bit set). Branch-free over the bits, so
// it vectorises: ~32 k cells of the default map, about 1 % of a frame's processing.
std::size_t non_finite_cells(const AlignedVector<float>& power) {
  std::size_t bad = 0;
  const float* p = power.data();
  for (std::size_t i = 0; i < power.size(); ++i) {
    std::uint32_t bits;
    std::memcpy(&bits, p + i, sizeof bits);
    bad += (bits & 0x7f800000u) == 0x7f800000u;
  }
  return bad;
}

}  // namespace

void FrameProcessor::process(const FrameCube& frame, std::vector<Detection>& out) {
  rd_->run(frame, power_);
  // A NaN or infinite sample (a float .npy can hold them; no ADC does) spreads through both FFTs
  // to the whole map, where every CFAR comparison is false: the frame would report no detection,
  // a silent wrong answer. Sums beyond the float range (samples ~1e36) end the same way.
  if (const std::size_t bad = non_finite_cells(power_.power); bad != 0) {
    throw InputError("the frame's range-Doppler map has " + std::to_string(bad) + " of " +
                     std::to_string(power_.power.size()) +
                     " cells NaN or infinite: the frame holds NaN or infinite samples, or samples too large for "
                     "float FFTs; expected finite ADC samples");
  }
  cfar_->detect(power_, hits_);
  group_peaks(power_, hits_, options_.max_detections, mask_, peaks_);
  out.clear();
  if (out.capacity() < options_.max_detections) out.reserve(options_.max_detections);
  for (const CfarHit& peak : peaks_) {
    Detection d;
    measure(peak, d);
    out.push_back(d);
  }
}

void FrameProcessor::measure(const CfarHit& peak, Detection& det) {
  const std::size_t R = power_.range_bins, D = power_.doppler_bins;
  const std::size_t r = peak.range_bin, c = peak.doppler_col;
  const double p = power_.at(r, c);
  // Sub-bin offsets from the non-coherent sum (window-matched three-point estimator, dsp), on
  // powers with the mean noise power taken off: E[P] = S + mu, so sqrt(P) would overstate the weak
  // side bins at low SNR and pull the estimate towards the bin centre.
  const double mu = std::max(static_cast<double>(peak.noise_mean), std::numeric_limits<double>::min());
  auto signal = [mu](double power) { return std::max(power - mu, 1e-6 * mu); };
  double dr = 0.0;
  if (r > 0 && r + 1 < R)
    dr = range_interp_->offset_from_powers(signal(power_.at(r - 1, c)), signal(p), signal(power_.at(r + 1, c)));
  const double dd = doppler_interp_->offset_from_powers(signal(power_.at(r, (c + D - 1) % D)), signal(p),
                                                        signal(power_.at(r, (c + 1) % D)));
  det.range_bin = static_cast<std::uint32_t>(r);
  det.doppler_bin = static_cast<std::int32_t>(power_.doppler_bin(c));
  det.range_m = range_of_bin_m(static_cast<double>(r) + dr);
  det.velocity_mps = velocity_of_bin_mps(static_cast<double>(det.doppler_bin) + dd);

  // SNR per channel after both FFTs, of the tone's true peak: the cell's power is divided by the
  // scalloping loss at the interpolated offsets before the noise is taken off.
  const double scallop_r = scalloping_power_ratio(range_window_, rd_->config().range_fft_size, dr);
  const double scallop_d = scalloping_power_ratio(doppler_window_, rd_->config().doppler_fft_size, dd);
  const double scallop = scallop_r * scallop_d;
  const double rho = std::max((p / scallop - mu) / mu, 1e-3);
  det.power = p;
  det.noise_power = peak.noise_mean;
  det.snr_db = 10.0 * std::log10(rho);

  // Angle: the cell's virtual-channel snapshot, TDM-compensated for the measured velocity.
  rd_->cube().snapshot(r, c, snapshot_);
  if (options_.velocity_extension) {
    const TdmHypothesis h = tdm_->resolve(snapshot_, det.velocity_mps, compensated_);
    det.velocity_mps = h.velocity_mps;
  } else {
    tdm_->compensate(snapshot_, det.velocity_mps, compensated_);
  }
  const AngleEstimate a = angle_->estimate(compensated_);
  det.azimuth_rad = a.azimuth_rad;
  det.elevation_rad = a.elevation_rad;
  det.has_elevation = a.has_elevation;

  // Variances (measurement.hpp), each at the SNR of the cells its estimator uses (straddle): the range
  // interpolator's three cells share Doppler column c, which holds rho * scallop_d; the Doppler ones
  // share range row r (rho * scallop_r); the angle snapshot is the peak cell itself (rho * scallop).
  const std::size_t K = rd_->virtual_channels();
  const double range_bin_m = range_of_bin_m(1.0), velocity_bin_mps = velocity_of_bin_mps(1.0);
  det.range_var_m2 = range_var_->variance_bins2(dr, rho * scallop_d, K) * range_bin_m * range_bin_m;
  det.velocity_var_m2ps2 = doppler_var_->variance_bins2(dd, rho * scallop_r, K) * velocity_bin_mps * velocity_bin_mps;
  constexpr double kPi = std::numbers::pi;
  const double rho_cell = rho * scallop;
  const double var_u = frequency_variance_per_sample_snr(azimuth_moments_, rho_cell) / (kPi * kPi);
  const double cos_el = std::max(std::cos(a.elevation_rad), 1e-3);
  const double cos_az = std::max(std::cos(a.azimuth_rad), 1e-3);
  det.azimuth_var_rad2 = var_u / (cos_az * cos_el * cos_az * cos_el);
  if (a.has_elevation) {
    const double nm = static_cast<double>(array_.azimuth_channels.size());
    const double ne = static_cast<double>(array_.elevation_channels.size());
    const double dh = elev_row_mean_h_ - main_row_mean_h_;
    const double var_phase = 1.0 / (2.0 * rho_cell * nm) + 1.0 / (2.0 * rho_cell * ne) + kPi * kPi * dh * dh * var_u;
    const double dv = array_.elevation_dv;
    det.elevation_var_rad2 = var_phase / (kPi * dv * kPi * dv) / (cos_el * cos_el);
  }
}

void FrameProcessor::range_azimuth_map(std::vector<float>& out) {
  // Sum over Doppler of |B_k|^2, B_k = sum_e z_e exp(+j 2 pi k h_e / N) (the azimuth FFT of
  // AngleFftEstimator: window w_e, element positions h_e, k = i - N/2), z = TDM-compensated snapshot.
  // Expanding the square, |B_k|^2 = sum_{f,e} z_f conj(z_e) exp(j 2 pi k (h_f - h_e) / N): the summed
  // spectrum is the N-point DFT of the lag sums rho_d = sum_cells sum_{h_f - h_e = d} z_f conj(z_e)
  // (rho_{-d} = conj(rho_d)). So each cell costs one pass over its element pairs (36 for 8 elements)
  // instead of a zero-padded N-point FFT, and the DFT is done once per range bin. Lag sums are
  // accumulated in double: the result equals the per-cell float FFT map within float rounding.
  const std::size_t R = power_.range_bins, D = power_.doppler_bins, N = options_.angle.fft_size;
  const std::size_t V = array_.size(), E = array_.azimuth_channels.size();
  const int h0 = array_.azimuth_h.front();
  const auto aw = make_window(options_.angle.window, array_.azimuth_aperture());
  std::vector<float> w(E);
  int max_lag = 0;
  for (std::size_t e = 0; e < E; ++e) {
    w[e] = aw[static_cast<std::size_t>(array_.azimuth_h[e] - h0)];
    max_lag = std::max(max_lag, array_.azimuth_h[e] - h0);
  }
  struct Pair { std::size_t f, e, lag; };
  std::vector<Pair> pairs;  // ordered pairs with h_f - h_e >= 0
  for (std::size_t f = 0; f < E; ++f)
    for (std::size_t e = 0; e < E; ++e)
      if (array_.azimuth_h[f] >= array_.azimuth_h[e])
        pairs.push_back({f, e, static_cast<std::size_t>(array_.azimuth_h[f] - array_.azimuth_h[e])});
  const std::size_t L = static_cast<std::size_t>(max_lag) + 1;
  std::vector<std::complex<double>> rho(R * L, {0.0, 0.0});
  // The TDM compensation of a column depends on its velocity only: the compensator's per-channel
  // factors (its output for an all-ones snapshot) are taken once per column, times the taper.
  std::vector<cf32> ones(V, cf32(1.0f, 0.0f)), rot(V), rotw(E * D);  // rotw[e * D + c]
  for (std::size_t c = 0; c < D; ++c) {
    tdm_->compensate(ones, velocity_of_bin_mps(static_cast<double>(power_.doppler_bin(c))), rot);
    for (std::size_t e = 0; e < E; ++e) rotw[e * D + c] = rot[array_.azimuth_channels[e]] * w[e];
  }
  // One range bin at a time: each channel's Doppler row is contiguous in the cube, so z_e over all
  // columns is formed from contiguous rows, and each pair's sum over columns is a vectorisable
  // reduction (float products, double accumulation).
  const RangeDopplerCubeView view = rd_->cube();
  std::vector<float> zr(E * D), zi(E * D);
  for (std::size_t r = 0; r < R; ++r) {
    for (std::size_t e = 0; e < E; ++e) {
      const cf32* row = view.data + array_.azimuth_channels[e] * view.channel_stride + r * view.doppler_bins;
      const cf32* rw = rotw.data() + e * D;
      for (std::size_t c = 0; c < D; ++c) {
        // written out: std::complex's operator* takes a slow path for NaN/inf results
        const float xr = row[c].real(), xi = row[c].imag(), yr = rw[c].real(), yi = rw[c].imag();
        zr[e * D + c] = xr * yr - xi * yi;
        zi[e * D + c] = xr * yi + xi * yr;
      }
    }
    std::complex<double>* acc = rho.data() + r * L;
    for (const Pair& p : pairs) {
      // z_f conj(z_e) = (a + jb)(c - jd) = (ac + bd) + j(bc - ad)
      const float *a = zr.data() + p.f * D, *b = zi.data() + p.f * D;
      const float *cc = zr.data() + p.e * D, *d = zi.data() + p.e * D;
      double sre = 0.0, sim = 0.0;
      for (std::size_t c = 0; c < D; ++c) {
        sre += static_cast<double>(a[c] * cc[c] + b[c] * d[c]);
        sim += static_cast<double>(b[c] * cc[c] - a[c] * d[c]);
      }
      acc[p.lag] += std::complex<double>(sre, sim);
    }
  }
  // Twiddles exp(j 2 pi m / N), m = k d mod N.
  std::vector<std::complex<double>> tw(N);
  for (std::size_t m = 0; m < N; ++m)
    tw[m] = std::polar(1.0, 2.0 * std::numbers::pi * static_cast<double>(m) / static_cast<double>(N));
  out.assign(R * N, 0.0f);
  for (std::size_t r = 0; r < R; ++r) {
    const std::complex<double>* acc = rho.data() + r * L;
    for (std::size_t i = 0; i < N; ++i) {
      const std::size_t k = (i + N - N / 2) % N;
      double s = acc[0].real();
      for (std::size_t d = 1; d < L; ++d) s += 2.0 * (acc[d] * tw[(k * d) % N]).real();
      out[r * N + i] = static_cast<float>(std::max(s, 0.0));  // a power: >= 0 in exact arithmetic
    }
  }
}

// ---- ParallelFrameProcessor ----------------------------------------------------------------------
// Measured before this pool (18 Dec, contended 2-core VM, AWR1843 frames, a harness that timed each
// frame and sampled both threads' CPU clocks): a frame processed while the other worker was also on
// a core took as long as a frame on one thread (median 0.911 vs 0.903 ms, p10 0.880 vs 0.867 ms), so
// two workers do not slow each other down through memory bandwidth or the L3 by more than ~1-2 %;
// starting and joining a thread cost 30 us (0.4 % of a 16-frame batch). What is left is scheduling:
// with the fixed split used before (worker w took frames w, w + n, ...) a worker that lost its core
// for a few milliseconds (another task, the hypervisor) held the whole batch back by that long. Here
// the frames are taken one at a time from a shared counter, so the other worker goes on with them,
// and the helper threads live as long as the processor, so that process() allocates nothing (no
// std::thread, no error vector per batch).
// After (BM_FramesParallel/awr1843, old and new builds alternated, 20 runs each of 5 x 0.1 s, the
// bench's session given the CPU over the other sessions (autogroup nice -20), so near-quiet): 2/1
// ratio median 1.97x, 1.68-2.16x, 2 runs below 1.7x (before: median 1.47x, 1.32-2.11x, 16 below);
// 16-frame batch on 2 threads 7.1-8.7 ms (before 8.0-12.9 ms). The runs under 1.7x fell in a period
// when one vCPU was 22 % slower than the other (16 frames on one thread pinned to each: 14.1-14.6 vs
// 17.0-18.6 ms): with whole frames as the unit, the ceiling is then ~1.78x against the fast one.
struct ParallelFrameProcessor::Pool {
  // One batch, written by process() before the generation is bumped (the release of `generation`
  // publishes it), read by the helpers after they see the new generation.
  std::span<const FrameCube> frames;
  std::vector<std::vector<Detection>>* out = nullptr;
  std::atomic<std::size_t> next_frame{0};
  std::atomic<bool> failed{false};
  // Per worker: the lowest frame index whose processing threw, and its exception.
  struct Failure {
    std::size_t frame = std::numeric_limits<std::size_t>::max();
    std::exception_ptr error;
  };
  std::vector<Failure> failures;
  std::atomic<std::uint64_t> generation{0};  // bumped once per batch (and once to stop)
  std::atomic<std::size_t> helpers_busy{0};  // helpers still in the current batch
  std::atomic<bool> stop{false};             // set before the last generation bump
  std::vector<std::thread> helpers;
};

ParallelFrameProcessor::ParallelFrameProcessor(const RadarConfig& radar, const ProcessingOptions& options,
                                               std::size_t threads) {
  if (threads < 1) throw ConfigError("--threads must be >= 1 (got " + std::to_string(threads) + ")");
  for (std::size_t i = 0; i < threads; ++i) workers_.push_back(std::make_unique<FrameProcessor>(radar, options));
  if (threads == 1) return;
  pool_ = std::make_unique<Pool>();
  pool_->failures.resize(threads);
  pool_->helpers.reserve(threads - 1);
  try {
    for (std::size_t w = 1; w < threads; ++w) {
      pool_->helpers.emplace_back([this, w] {
        Pool& p = *pool_;
        std::uint64_t seen = 0;
        for (;;) {
          p.generation.wait(seen, std::memory_order_acquire);
          seen = p.generation.load(std::memory_order_acquire);
          if (p.stop.load(std::memory_order_relaxed)) return;
          run_worker(w);
          if (p.helpers_busy.fetch_sub(1, std::memory_order_acq_rel) == 1) p.helpers_busy.notify_one();
        }
      });
    }
  } catch (...) {
    stop_helpers();
    throw;
  }
}

ParallelFrameProcessor::~ParallelFrameProcessor() { stop_helpers(); }

void ParallelFrameProcessor::stop_helpers() noexcept {
  if (!pool_) return;
  pool_->stop.store(true, std::memory_order_relaxed);
  pool_->generation.fetch_add(1, std::memory_order_release);
  pool_->generation.notify_all();
  for (auto& t : pool_->helpers) t.join();
  pool_->helpers.clear();
}

// Worker w's part of the current batch: frames taken from the shared counter until none is left or
// a frame has thrown. A frame is always processed once taken, and the counter hands out indices in
// increasing order, so every frame below the lowest failing one is processed, whatever the timing.
void ParallelFrameProcessor::run_worker(std::size_t w) {
  Pool& p = *pool_;
  const std::size_t n = p.frames.size();
  Pool::Failure& failure = p.failures[w];
  auto one = [&](std::size_t i) {
    try {
      workers_[w]->process(p.frames[i], (*p.out)[i]);
    } catch (...) {
      if (i < failure.frame) {
        failure.frame = i;
        failure.error = std::current_exception();
      }
      p.failed.store(true, std::memory_order_relaxed);
    }
  };
  if (w == 0) one(0);  // worker 0 (the caller) takes frames[0]: first() holds that frame's maps
  while (!p.failed.load(std::memory_order_relaxed)) {
    const std::size_t i = p.next_frame.fetch_add(1, std::memory_order_relaxed);
    if (i >= n) break;
    one(i);
  }
}

void ParallelFrameProcessor::process(std::span<const FrameCube> frames, std::vector<std::vector<Detection>>& out) {
  out.resize(frames.size());
  if (!pool_ || frames.size() <= 1) {
    for (std::size_t i = 0; i < frames.size(); ++i) workers_[0]->process(frames[i], out[i]);
    return;
  }
  Pool& p = *pool_;
  p.frames = frames;
  p.out = &out;
  p.next_frame.store(1, std::memory_order_relaxed);
  p.failed.store(false, std::memory_order_relaxed);
  for (auto& f : p.failures) f = Pool::Failure{};
  p.helpers_busy.store(p.helpers.size(), std::memory_order_relaxed);
  p.generation.fetch_add(1, std::memory_order_release);
  p.generation.notify_all();
  run_worker(0);
  for (std::size_t busy; (busy = p.helpers_busy.load(std::memory_order_acquire)) != 0;)
    p.helpers_busy.wait(busy, std::memory_order_acquire);
  const Pool::Failure* first_failure = nullptr;
  for (const auto& f : p.failures)
    if (f.error && (first_failure == nullptr || f.frame < first_failure->frame)) first_failure = &f;
  if (first_failure != nullptr) std::rethrow_exception(first_failure->error);
}

}  // namespace drn
