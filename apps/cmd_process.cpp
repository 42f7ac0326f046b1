// drn process INPUT --radar CFG [--board NAME] --out DIR [--cfar ca|go|so|os] [--pfa P] [--threads N]
// Runs the processing chain (range/Doppler FFTs, CFAR, peak grouping, angle, measurements with
// variances) over every frame of a .bin or .npy capture and writes
//   DIR/detections.csv       one row per detection (header below, then standard deviations),
//   DIR/range_doppler.png    range-Doppler map of the first frame, detections circled,
//   DIR/range_azimuth.png    range-azimuth map of the first frame, detections circled,
// then prints a summary whose last line is `frames=N detections=D ms_per_frame=T` (T: processing
// time per frame, file reading and writing excluded; with N threads, the time of the worker that
// processed the frame, so N threads process about N/T frames per millisecond). Outputs are written
// to temporary files and renamed at the end, so bad input (exit code 2) leaves no partial output
// behind.
//
// How the run is organised (what makes it short; see /work/notes/readme-speed.md for the figures):
//  - FFTW plans come from a per-user wisdom cache (default_fftw_wisdom_cache_path()) unless
//    --wisdom FILE or --no-wisdom-cache says otherwise; only the first run on a machine measures.
//  - N workers (default: every hardware thread) each read their own frames (i = w, w + N, ...)
//    into one reused cube and process them, so one worker's reading overlaps the others' processing; the main thread
//    writes the CSV rows in frame order as frames complete (a bounded ring of results).
//  - The worker that processes frame 0 takes the plots' maps right after it; a separate thread
//    draws and encodes the two PNGs (drn::image's rasteriser; no OpenCV is loaded) while the other
//    frames are processed when the workers leave a core free, else after the last frame, so that
//    they never slow the frames.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "commands.hpp"
#include "drn/data/capture.hpp"
#include "drn/data/errors.hpp"
#include "drn/data/radar_config.hpp"
#include "drn/detection/frame_processor.hpp"
#include "drn/detection/plots.hpp"
#include "drn/dsp/fftw_support.hpp"
#include "interrupt.hpp"

namespace drn::cli {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr double kDeg = 180.0 / std::numbers::pi;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct ProcessArgs {
  std::string input, radar, board, out, cfar = "ca", window = "hann", fft_plan = "measure", wisdom;
  double pfa = 1e-5;
  int threads = 0;  ///< 0: every hardware thread (at most one per frame)
  int max_detections = 64;
  int range_pad = 1, doppler_pad = 1;
  bool unsigned_words = false;
  bool plots = true;  ///< --no-plots: detections.csv only (batch runs)
  bool wisdom_cache = true;  ///< --no-wisdom-cache: plan without the per-user FFTW wisdom cache
  bool timings = false;      ///< --timings: phase times and the wisdom cache's use on stderr
};

// Temporary output files, removed unless committed (and on Ctrl-C: interrupt.hpp).
class PendingOutputs {
 public:
  fs::path temp_for(const fs::path& final_path) {
    const fs::path tmp = final_path.parent_path() / ("." + final_path.filename().string() + ".tmp");
    pending_.push_back({tmp, final_path});
    cleanup_.emplace_back(std::make_unique<CleanupPath>(tmp));
    return tmp;
  }
  void commit() {
    const CriticalSection all_files;  // an interrupt waits until every file is in place
    for (const auto& [tmp, final_path] : pending_) fs::rename(tmp, final_path);
    pending_.clear();
  }
  ~PendingOutputs() {
    std::error_code ec;
    for (const auto& [tmp, final_path] : pending_) fs::remove(tmp, ec);
  }

 private:
  std::vector<std::pair<fs::path, fs::path>> pending_;
  std::vector<std::unique_ptr<CleanupPath>> cleanup_;
};

void write_csv_rows(std::FILE* os, std::size_t frame, const std::vector<Detection>& dets) {
  for (const Detection& d : dets) {
    std::fprintf(os, "%zu,%.4f,%.4f,%.3f,%.3f,%.2f,%u,%d,%.5f,%.5f,%.4f,%.4f\n", frame, d.range_m, d.velocity_mps,
                 d.azimuth_rad * kDeg, d.elevation_rad * kDeg, d.snr_db, d.range_bin, d.doppler_bin,
                 std::sqrt(d.range_var_m2), std::sqrt(d.velocity_var_m2ps2), std::sqrt(d.azimuth_var_rad2) * kDeg,
                 std::sqrt(d.elevation_var_rad2) * kDeg);
  }
}

// The two heat maps of frame 0, in dB with their axes: taken from the FrameProcessor that has just
// processed frame 0 (take_plots), drawn and encoded later on another thread (write_plots).
struct PlotData {
  std::vector<float> rd_db, ra_db;
  std::size_t range_bins = 0, doppler_bins = 0, azimuth_cols = 0;
  HeatmapAxes rd, ra;
  std::vector<PlotMarker> rd_marks, ra_marks;
};

PlotData take_plots(FrameProcessor& proc, const std::vector<Detection>& dets, const std::string& input_name) {
  PlotData pd;
  const RangeDopplerPower& map = proc.power_map();
  const std::size_t R = map.range_bins, D = map.doppler_bins;
  pd.range_bins = R;
  pd.doppler_bins = D;
  pd.rd_db.resize(R * D);
  for (std::size_t i = 0; i < R * D; ++i) pd.rd_db[i] = 10.0f * std::log10(std::max(map.power[i], 1e-30f));
  // columns: signed Doppler bins -D/2 .. D/2-1 (the map is fft-shifted), rows: range bins
  const double dv = proc.velocity_of_bin_mps(1.0), dr = proc.range_of_bin_m(1.0);
  HeatmapAxes& rd = pd.rd;
  rd.title = "Range-Doppler map, frame 0 of " + input_name;
  rd.x_label = "radial velocity (m/s), positive receding";
  rd.y_label = "range (m)";
  rd.colorbar_label = "power (dB, sum over virtual channels)";
  rd.x_min = (-static_cast<double>(D / 2) - 0.5) * dv;
  rd.x_max = (static_cast<double>(D - D / 2) - 0.5) * dv;
  rd.y_min = -0.5 * dr;
  rd.y_max = (static_cast<double>(R) - 0.5) * dr;
  for (const Detection& d : dets) pd.rd_marks.push_back({d.doppler_bin * dv, d.range_bin * dr});

  // Range-azimuth: beam power summed over Doppler, resampled from the u grid to 1-degree columns.
  std::vector<float> ra;
  proc.range_azimuth_map(ra);
  const std::size_t A = proc.options().angle.fft_size;
  const int kCols = 161;  // -80 .. 80 degrees
  pd.azimuth_cols = kCols;
  pd.ra_db.resize(R * kCols);
  for (int c = 0; c < kCols; ++c) {
    const double u = std::sin((-80.0 + c) / kDeg);
    const double idx = u * static_cast<double>(A) / 2.0 + static_cast<double>(A / 2);  // u_i = 2 (i - A/2) / A
    const std::size_t i0 = std::min<std::size_t>(static_cast<std::size_t>(std::floor(idx)), A - 1);
    const std::size_t i1 = std::min<std::size_t>(i0 + 1, A - 1);
    const double f = idx - std::floor(idx);
    for (std::size_t r = 0; r < R; ++r) {
      const double p = ra[r * A + i0] * (1 - f) + ra[r * A + i1] * f;
      pd.ra_db[r * kCols + c] = 10.0f * static_cast<float>(std::log10(std::max(p, 1e-30)));
    }
  }
  HeatmapAxes& az = pd.ra;
  az.title = "Range-azimuth map (beam power summed over Doppler), frame 0";
  az.x_label = "azimuth (deg), positive towards +h";
  az.y_label = "range (m)";
  az.colorbar_label = "beam power (dB)";
  az.x_min = -80.5;
  az.x_max = 80.5;
  az.y_min = -0.5 * dr;
  az.y_max = (static_cast<double>(R) - 0.5) * dr;
  az.dynamic_range_db = 50.0;
  for (const Detection& d : dets) pd.ra_marks.push_back({d.azimuth_rad * kDeg, d.range_bin * dr});
  return pd;
}

// Results of frames in flight, handed from the workers to the CSV writer in frame order. Worker
// threads process frames out of order; frame i waits for its slot (i mod size) until frame
// i - size has been written, so memory stays bounded for a capture of any length.
class ResultRing {
 public:
  explicit ResultRing(std::size_t size, std::size_t max_detections) : slots_(size), ready_(size, -1) {
    for (auto& s : slots_) s.reserve(max_detections);
  }
  /// Worker side: blocks until frame's slot is free, then stores dets. Returns false if aborted.
  bool put(std::size_t frame, const std::vector<Detection>& dets) {
    std::unique_lock<std::mutex> lock(m_);
    const std::size_t k = frame % slots_.size();
    freed_.wait(lock, [&] { return aborted_ || frame < written_ + slots_.size(); });
    if (aborted_) return false;
    slots_[k].assign(dets.begin(), dets.end());
    ready_[k] = static_cast<long long>(frame);
    filled_.notify_all();
    return true;
  }
  /// Writer side: blocks until `frame` is available (false if aborted), then calls use(dets) and
  /// frees the slot.
  template <class Use>
  bool take(std::size_t frame, Use&& use) {
    const std::size_t k = frame % slots_.size();
    {
      std::unique_lock<std::mutex> lock(m_);
      filled_.wait(lock, [&] { return aborted_ || ready_[k] == static_cast<long long>(frame); });
      if (aborted_) return false;
    }
    use(slots_[k]);  // the slot is not touched by workers until written_ moves past it
    {
      std::lock_guard<std::mutex> lock(m_);
      ++written_;
    }
    freed_.notify_all();
    return true;
  }
  void abort() {
    {
      std::lock_guard<std::mutex> lock(m_);
      aborted_ = true;
    }
    freed_.notify_all();
    filled_.notify_all();
  }

 private:
  std::mutex m_;
  std::condition_variable freed_, filled_;
  std::vector<std::vector<Detection>> slots_;
  std::vector<long long> ready_;
  std::size_t written_ = 0;
  bool aborted_ = false;
};

void run_process(const ProcessArgs& a) {
  const auto t_start = Clock::now();
  if (!(a.pfa > 0.0 && a.pfa < 1.0)) throw InputError("--pfa " + std::to_string(a.pfa) + ": expected a probability in (0, 1)");
  if (a.threads < 0 || a.threads > 256) throw InputError("--threads " + std::to_string(a.threads) + ": expected 1..256 (0: one per hardware thread)");
  // Each of the 4 x threads result slots reserves max_detections detections up front.
  if (a.max_detections < 1 || a.max_detections > 100000)
    throw InputError("--max-detections " + std::to_string(a.max_detections) + ": expected 1..100000");
  if (a.range_pad < 1 || a.doppler_pad < 1) throw InputError("--range-pad/--doppler-pad: expected factors >= 1");
  if (a.fft_plan != "measure" && a.fft_plan != "estimate")
    throw InputError("--fft-plan '" + a.fft_plan + "': expected measure or estimate");
  // The plots (frame 0's maps, drawn and PNG-encoded) run alongside the workers only when a core is
  // left over for them. Otherwise they wait for the frames: on the 2-core development VM (a PVM
  // guest) a plot thread and the (then OpenCV) renderer's loader beside one worker made its frames 1.05-1.7x
  // slower even on separate cores (their mmap/munmap/mprotect calls shoot down the TLB of every
  // core running the process, ~3 % of the worker's samples in pvm_irq_enable/pvm_flush_tlb_multi,
  // plus the shared L3), and two PNG threads beside it took a core from it (1.5-3x).
  const unsigned hw_threads = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t requested_threads = a.threads == 0 ? hw_threads : static_cast<std::size_t>(a.threads);
  const bool plots_alongside = hw_threads > requested_threads + 1;
  const std::optional<std::string> board = a.board.empty() ? std::nullopt : std::optional<std::string>(a.board);
  const RadarConfig radar = load_radar(a.radar, board);

  ProcessingOptions opt;
  opt.cfar.kind = parse_cfar_kind(a.cfar);
  opt.cfar.pfa = a.pfa;
  opt.range_window = parse_window(a.window);
  opt.doppler_window = opt.range_window;
  opt.max_detections = static_cast<std::size_t>(a.max_detections);
  opt.range_zero_pad = static_cast<std::size_t>(a.range_pad);
  opt.doppler_zero_pad = static_cast<std::size_t>(a.doppler_pad);
  opt.rigor = a.fft_plan == "measure" ? FftPlanRigor::kMeasure : FftPlanRigor::kEstimate;
  // Wisdom: an explicit --wisdom FILE, else the per-user cache (measure only: estimate plans use none).
  opt.wisdom_file = !a.wisdom.empty() ? a.wisdom : (a.wisdom_cache ? default_fftw_wisdom_cache_path() : std::string());

  CaptureOptions copt;
  copt.reinterpret_unsigned = a.unsigned_words;
  auto reader = open_capture(a.input, radar, copt);
  std::mutex reader_mutex;  // readers keep staging buffers: one read at a time (the workers' reads
                            // still overlap the other workers' processing)
  const std::size_t frames = reader->frame_count();
  if (frames == 0) throw InputError(a.input + ": the capture holds no frames");
  const double t_open = seconds_since(t_start);

  std::size_t threads = static_cast<std::size_t>(a.threads);
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads = std::min({threads, frames, std::size_t{256}});

  const fs::path out_dir = a.out;
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec || !fs::is_directory(out_dir)) throw InputError("--out " + a.out + ": cannot create the directory (" + ec.message() + ")");
  PendingOutputs pending;
  const fs::path csv_tmp = pending.temp_for(out_dir / "detections.csv");
  const fs::path rd_tmp = a.plots ? pending.temp_for(out_dir / "range_doppler.png") : fs::path();
  const fs::path ra_tmp = a.plots ? pending.temp_for(out_dir / "range_azimuth.png") : fs::path();
  // Each temporary file is created in a critical section: one created after an interrupt's clean-up
  // would stay (interrupt.hpp).
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> csv = [&] {
    const CriticalSection creating;
    return std::unique_ptr<std::FILE, int (*)(std::FILE*)>(std::fopen(csv_tmp.c_str(), "w"), &std::fclose);
  }();
  if (!csv) throw InputError("cannot write " + csv_tmp.string());
  std::fputs("frame,range_m,velocity_mps,azimuth_deg,elevation_deg,snr_db,range_bin,doppler_bin,"
             "range_std_m,velocity_std_mps,azimuth_std_deg,elevation_std_deg\n", csv.get());

  // Workers: construct (plan) in parallel (the FFTW planner is serialised, buffer set-up is not),
  // then each takes the next unread frame, reads it and processes it. Frames go to whichever worker
  // is free rather than w, w + N, ... to worker w, so that a worker that loses its core for a while
  // (a shared machine) does not hold its whole share back (ParallelFrameProcessor does the same; see
  // detection/src/frame_processor.cpp). A frame's detections do not depend on the worker.
  std::vector<std::unique_ptr<FrameProcessor>> procs(threads);
  ResultRing ring(4 * threads, opt.max_detections);
  std::vector<std::exception_ptr> errors(threads + 1);  // + 1: the plot thread
  // Per worker: the frame whose reading or processing threw (0 for a set-up error). Frames are
  // taken in index order and every frame taken is finished, so the lowest failing frame's error is
  // the one reported, whatever the timing.
  std::vector<std::size_t> error_frame(threads, 0);
  std::size_t next_frame = 0;  // the next frame to read; under reader_mutex
  std::vector<double> processing_s(threads, 0.0), reading_s(threads, 0.0), setup_s(threads, 0.0);
  std::jthread plot_thread;
  double plot_maps_s = 0.0, plot_rd_s = 0.0, plot_ra_s = 0.0;
  std::atomic<bool> failed{false};
  const std::string input_name = fs::path(a.input).filename().string();

  std::shared_ptr<PlotData> plot_data;  // frame 0's maps when they wait for the workers
  auto draw_plots = [&](std::shared_ptr<PlotData> pd, bool spare_core) {
    // Background work: at a lower priority (Linux nice is per thread), the two PNGs in
    // parallel only when spare_core (a core free of workers for the second one).
    ::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), 10);
    auto draw_ra = [&] {
      try {
        const auto t0 = Clock::now();
        const CriticalSection creating;  // as the CSV's
        write_heatmap_png(ra_tmp, pd->ra_db, pd->range_bins, pd->azimuth_cols, pd->ra, pd->ra_marks);
        plot_ra_s = seconds_since(t0);
      } catch (...) {
        errors[threads] = std::current_exception();
      }
    };
    try {
      std::thread ra;
      if (spare_core) {
        ra = std::thread([&] {
          ::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), 10);
          draw_ra();
        });
      }
      try {
        const auto t0 = Clock::now();
        const CriticalSection creating;  // as the CSV's
        write_heatmap_png(rd_tmp, pd->rd_db, pd->range_bins, pd->doppler_bins, pd->rd, pd->rd_marks);
        plot_rd_s = seconds_since(t0);
      } catch (...) {
        if (ra.joinable()) ra.join();
        throw;
      }
      if (ra.joinable()) {
        ra.join();
      } else {
        draw_ra();
      }
    } catch (...) {
      errors[threads] = std::current_exception();
    }
  };
  auto worker = [&](std::size_t w) {
    std::size_t i = 0;
    try {
      const auto t0 = Clock::now();
      procs[w] = std::make_unique<FrameProcessor>(radar, opt);
      setup_s[w] = seconds_since(t0);
      FrameCube cube;
      std::vector<Detection> dets;
      dets.reserve(opt.max_detections);
      for (;;) {
        const auto tr = Clock::now();
        {
          std::lock_guard<std::mutex> lock(reader_mutex);
          if (failed || next_frame >= frames) break;
          i = next_frame++;
          reader->read_frame(i, cube);
        }
        const auto tp = Clock::now();
        try {
          procs[w]->process(cube, dets);
        } catch (const InputError& e) {
          throw InputError(a.input + " frame " + std::to_string(i) + ": " + e.what());  // which frame
        }
        processing_s[w] += std::chrono::duration<double>(Clock::now() - tp).count();
        reading_s[w] += std::chrono::duration<double>(tp - tr).count();
        if (i == 0 && a.plots) {
          // Frame 0's maps, before this processor moves on to its next frame; drawn elsewhere.
          const auto tm = Clock::now();
          auto pd = std::make_shared<PlotData>(take_plots(*procs[w], dets, input_name));
          plot_maps_s = seconds_since(tm);
          if (plots_alongside) {
            plot_thread = std::jthread(draw_plots, pd, hw_threads > threads + 2);
          } else {
            plot_data = std::move(pd);
          }
        }
        if (!ring.put(i, dets)) break;
      }
    } catch (...) {
      errors[w] = std::current_exception();
      error_frame[w] = i;
      failed = true;
      ring.abort();
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t w = 0; w < threads; ++w) pool.emplace_back(worker, w);

  // Main thread: CSV rows in frame order as the frames complete.
  std::size_t total_detections = 0;
  for (std::size_t i = 0; i < frames; ++i) {
    const bool ok = ring.take(i, [&](const std::vector<Detection>& dets) {
      write_csv_rows(csv.get(), i, dets);
      total_detections += dets.size();
    });
    if (!ok) break;
  }
  for (auto& t : pool) t.join();
  const double t_frames = seconds_since(t_start);
  if (plot_data) plot_thread = std::jthread(draw_plots, plot_data, hw_threads > 2);
  if (plot_thread.joinable()) plot_thread.join();
  const double t_plots = seconds_since(t_start);
  std::size_t first_failed = threads;
  for (std::size_t w = 0; w < threads; ++w)
    if (errors[w] && (first_failed == threads || error_frame[w] < error_frame[first_failed])) first_failed = w;
  if (first_failed < threads) std::rethrow_exception(errors[first_failed]);
  if (errors[threads]) std::rethrow_exception(errors[threads]);  // the plots'
  const bool csv_ok = std::ferror(csv.get()) == 0;
  if (std::fclose(csv.release()) != 0 || !csv_ok) throw InputError("cannot write " + csv_tmp.string());
  pending.commit();
  const double t_end = seconds_since(t_start);

  double total_processing_s = 0.0, total_reading_s = 0.0;
  for (std::size_t w = 0; w < threads; ++w) {
    total_processing_s += processing_s[w];
    total_reading_s += reading_s[w];
  }
  if (a.timings) {
    // Workers plan one after the other: the first to plan may measure, the others then find its wisdom.
    FftPlanningReport pr;
    for (const auto& p : procs) {
      const FftPlanningReport& r = p->planning_report();
      pr.wisdom_loaded = pr.wisdom_loaded || r.wisdom_loaded;
      pr.measured = pr.measured || r.measured;
      pr.wisdom_written = pr.wisdom_written || r.wisdom_written;
      pr.planning_s = std::max(pr.planning_s, r.planning_s);
    }
    std::fprintf(stderr,
                 "timings: open %.1f ms, worker set-up (planning %.1f ms) %.1f ms, frames done at %.1f ms, plots "
                 "done at %.1f ms, end %.1f ms; per frame: reading %.3f ms, processing %.3f ms (%zu threads)\n",
                 1e3 * t_open, 1e3 * pr.planning_s, 1e3 * setup_s[0], 1e3 * t_frames, 1e3 * t_plots, 1e3 * t_end,
                 1e3 * total_reading_s / static_cast<double>(frames),
                 1e3 * total_processing_s / static_cast<double>(frames), threads);
    if (a.plots)
      std::fprintf(stderr, "plots: maps of frame 0 %.1f ms, range_doppler.png %.1f ms, range_azimuth.png %.1f ms "
                   "(renderer load included in the first)\n", 1e3 * plot_maps_s, 1e3 * plot_rd_s, 1e3 * plot_ra_s);
    std::fprintf(stderr, "wisdom: %s; %s; %s\n", opt.wisdom_file.empty() ? "(none)" : opt.wisdom_file.c_str(),
                 pr.wisdom_loaded ? "loaded" : "not loaded", pr.measured ? (pr.wisdom_written ? "measured, written" : "measured, not written") : "all plans from wisdom");
  }

  const double ms_per_frame = 1e3 * total_processing_s / static_cast<double>(frames);
  std::cout << "input: " << a.input << " (" << frames << " frames of " << radar.num_loops() << " loops x "
            << radar.num_slots() << " slots x " << radar.num_rx() << " rx x " << radar.num_samples() << " samples)\n"
            << "cfar: " << a.cfar << " pfa " << a.pfa << ", window " << a.window << ", threads " << threads << "\n"
            << "wrote " << (out_dir / "detections.csv").string();
  if (a.plots)
    std::cout << ", " << (out_dir / "range_doppler.png").string() << ", " << (out_dir / "range_azimuth.png").string();
  std::cout << "\n";
  char last[128];
  std::snprintf(last, sizeof last, "frames=%zu detections=%zu ms_per_frame=%.3f", frames, total_detections, ms_per_frame);
  std::cout << last << "\n";
}

}  // namespace

void register_process(CLI::App& app) {
  auto a = std::make_shared<ProcessArgs>();
  auto* cmd = app.add_subcommand("process", "Detect targets in every frame of a .bin/.npy capture (CFAR, angles, CRLB variances)");
  cmd->add_option("INPUT", a->input, "capture: DCA1000 .bin or NumPy .npy")->required();
  cmd->add_option("--radar", a->radar, "radar configuration: TI mmWave CLI .cfg or drn radar .json")->required();
  cmd->add_option("--board", a->board, "antenna geometry preset (awr1843boost, iwr1843boost, ula)");
  cmd->add_option("--out", a->out, "output directory (created if needed)")->required();
  cmd->add_option("--cfar", a->cfar, "CFAR kind: ca, go, so or os (default ca)");
  cmd->add_option("--pfa", a->pfa, "false-alarm probability per cell (default 1e-5)");
  cmd->add_option("--threads", a->threads,
                  "worker threads, one frame each (default 0: one per hardware thread; results do not depend on it)");
  cmd->add_option("--max-detections", a->max_detections, "strongest detections kept per frame (default 64)");
  cmd->add_option("--window", a->window, "range and Doppler window: rect, hann, hamming, blackman, blackman-harris, taylor");
  cmd->add_option("--range-pad", a->range_pad, "range FFT zero-padding factor (default 1)");
  cmd->add_option("--doppler-pad", a->doppler_pad, "Doppler FFT zero-padding factor (default 1)");
  cmd->add_option("--fft-plan", a->fft_plan, "FFTW planning: measure (default, slower start) or estimate");
  cmd->add_flag("--unsigned-words", a->unsigned_words, ".npy holds unsigned 16-bit words: reinterpret as int16");
  cmd->add_option("--wisdom", a->wisdom,
                  "FFTW wisdom file instead of the per-user cache: read before planning if it exists, written "
                  "after measuring (plans measured once)");
  cmd->add_flag("--no-wisdom-cache{false}", a->wisdom_cache,
                "plan without the per-user FFTW wisdom cache ($XDG_CACHE_HOME/drn, else ~/.cache/drn)");
  cmd->add_flag("--timings", a->timings, "print the time of each phase and the use of FFTW wisdom on stderr");
  cmd->add_flag("--no-plots{false}", a->plots, "write detections.csv only, no range-Doppler/range-azimuth PNGs");
  cmd->callback([a] { run_process(*a); });
}

}  // namespace drn::cli
