#pragma once
// The per-frame processing chain: range/Doppler FFTs and integration (drn::dsp), 2-D CFAR, peak
// grouping, and one measurement per peak (sub-bin range and Doppler, TDM compensation, angle of
// arrival, SNR, variances; see measurement.hpp).
//
// A FrameProcessor owns every plan and buffer for one radar configuration and one set of
// processing options, made at construction; process() allocates nothing (after the first call has
// sized the caller's output vector). One instance per thread. ParallelFrameProcessor runs N of
// them on a batch of frames; the output equals one instance's, frame by frame.
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "drn/data/frame_cube.hpp"
#include "drn/data/radar_config.hpp"
#include "drn/detection/cfar.hpp"
#include "drn/detection/measurement.hpp"
#include "drn/dsp/angle_estimation.hpp"
#include "drn/dsp/fftw_support.hpp"
#include "drn/dsp/peak_interpolation.hpp"
#include "drn/dsp/range_doppler_map.hpp"
#include "drn/dsp/range_doppler_processor.hpp"
#include "drn/dsp/tdm_mimo.hpp"
#include "drn/dsp/windows.hpp"

namespace drn {

struct ProcessingOptions {
  WindowSpec range_window{WindowKind::kHann};
  WindowSpec doppler_window{WindowKind::kHann};
  std::size_t range_zero_pad = 1;    ///< range FFT size = samples * factor (factor >= 1)
  std::size_t doppler_zero_pad = 1;  ///< Doppler FFT size = loops (rounded up to even) * factor
  int clutter_removal = -1;          ///< -1: from the radar configuration (clutterRemoval), 0 off, 1 on
  /// CFAR; integrated_channels is set by the processor to the number of virtual channels.
  CfarParams cfar{};
  std::size_t max_detections = 64;   ///< strongest peaks kept per frame
  AngleFftConfig angle{};
  bool velocity_extension = false;   ///< resolve the TDM velocity ambiguity (TdmCompensator::resolve)
  FftPlanRigor rigor = FftPlanRigor::kMeasure;
  std::string wisdom_file;           ///< optional FFTW wisdom file
};

class FrameProcessor {
 public:
  /// Validates (ConfigError naming the option) and plans. May take a second with kMeasure.
  FrameProcessor(const RadarConfig& radar, const ProcessingOptions& options);
  ~FrameProcessor();
  FrameProcessor(const FrameProcessor&) = delete;
  FrameProcessor& operator=(const FrameProcessor&) = delete;

  /// Detections of one frame, strongest first (at most max_detections). Precondition:
  /// frame.shape() == radar.cube_shape() (InputError otherwise). No heap allocation once `out`
  /// has capacity max_detections (reserved here on the first call).
  void process(const FrameCube& frame, std::vector<Detection>& out);

  // ---- state of the last processed frame (for plots and reports) ----
  const RangeDopplerPower& power_map() const { return power_; }
  RangeDopplerCubeView cube() const { return rd_->cube(); }
  const std::vector<CfarHit>& cfar_hits() const { return hits_; }

  // ---- axes ----
  std::size_t range_bins() const { return rd_->range_bins(); }
  std::size_t doppler_bins() const { return rd_->doppler_bins(); }
  std::size_t range_fft_size() const { return rd_->config().range_fft_size; }
  std::size_t doppler_fft_size() const { return rd_->config().doppler_fft_size; }
  double range_of_bin_m(double bin) const;
  double velocity_of_bin_mps(double signed_bin) const;
  const VirtualArray& virtual_array() const { return array_; }
  const ProcessingOptions& options() const { return options_; }
  /// What FFT planning did at construction (wisdom loaded, transforms measured, wisdom written).
  const FftPlanningReport& planning_report() const { return rd_->planning_report(); }
  const RadarConfig& radar() const { return radar_; }

  /// Range-azimuth power map of the last frame: for every range bin, the azimuth beam power
  /// (angle FFT grid, increasing u_h) summed over all Doppler columns, each TDM-compensated for its
  /// own velocity. out is resized to range_bins x angle.fft_size (allocates; for plots only).
  void range_azimuth_map(std::vector<float>& out);
  /// u_h of angle FFT index i.
  double angle_grid_u(double index) const { return angle_->grid_u(index); }

 private:
  void measure(const CfarHit& peak, Detection& d);

  RadarConfig radar_;
  ProcessingOptions options_;
  std::unique_ptr<RangeDopplerProcessor> rd_;
  RangeDopplerPower power_;
  std::unique_ptr<CfarDetector> cfar_;
  std::vector<CfarHit> hits_, peaks_;
  std::vector<std::uint8_t> mask_;
  VirtualArray array_;
  std::unique_ptr<TdmCompensator> tdm_;
  std::unique_ptr<AngleFftEstimator> angle_;
  std::unique_ptr<PeakInterpolator> range_interp_, doppler_interp_;
  std::unique_ptr<InterpolatorVariance> range_var_, doppler_var_;
  std::vector<float> range_window_, doppler_window_;
  WindowMoments azimuth_moments_;
  double main_row_mean_h_ = 0.0, elev_row_mean_h_ = 0.0;
  std::vector<cf32> snapshot_, compensated_;
};

/// N FrameProcessors (one per worker thread) over batches of frames. Each frame is processed
/// entirely by one worker, so the result of frame i does not depend on the thread count or on which
/// worker took it (every worker has the same plans: FFTW reuses the first worker's measured wisdom).
///
/// The N - 1 helper threads are started once, by the constructor, and sleep between batches; the
/// calling thread is worker 0 and takes frames[0] first. The other frames are handed out one at a
/// time, in index order, to whichever worker is free (a shared counter), not split in advance: on a
/// shared machine one worker may lose its core for milliseconds, and with a fixed split the batch
/// would wait for that worker's whole share (see frame_processor.cpp for the measurements).
class ParallelFrameProcessor {
 public:
  /// threads >= 1 (ConfigError otherwise). Plans every worker and starts the helper threads.
  ParallelFrameProcessor(const RadarConfig& radar, const ProcessingOptions& options, std::size_t threads);
  ~ParallelFrameProcessor();
  ParallelFrameProcessor(const ParallelFrameProcessor&) = delete;
  ParallelFrameProcessor& operator=(const ParallelFrameProcessor&) = delete;
  std::size_t threads() const { return workers_.size(); }
  /// out[i] = detections of frames[i]; out is resized to frames.size(). No heap allocation once
  /// out has held a batch of this size (each out[i] keeps its capacity). When frames throw, the
  /// exception of the lowest-numbered failing frame is rethrown (every frame before it was
  /// processed, later ones may not be), whatever the thread count. Not to be called concurrently.
  void process(std::span<const FrameCube> frames, std::vector<std::vector<Detection>>& out);
  /// The processor of worker 0 (the calling thread). It takes frames[0] of every batch first; the
  /// maps it holds afterwards are those of the last frame it took (frames[0] only when it took no other).
  FrameProcessor& first() { return *workers_.front(); }

 private:
  struct Pool;
  void run_worker(std::size_t w);
  void stop_helpers() noexcept;
  std::vector<std::unique_ptr<FrameProcessor>> workers_;
  std::unique_ptr<Pool> pool_;  // null with one thread
};

}  // namespace drn
