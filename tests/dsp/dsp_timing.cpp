// Quick timing of the range-Doppler stage against the bare-FFTW baseline of bench/ (same binary,
// steady_clock, median of many repetitions, runs interleaved so that both see the same machine load).
// Not a test (timings on a shared machine are not pass/fail material): run it by hand,
//   drn_dsp_timing [loops slots rx samples] [reps]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include <fftw3.h>

#include "../../bench/bare_fftw.hpp"
#include "drn/dsp/angle_estimation.hpp"
#include "drn/dsp/range_doppler_processor.hpp"
#include "drn/dsp/tdm_mimo.hpp"
#include "drn/data/radar_config.hpp"

namespace {

// The machine is shared: the minimum over repetitions is the least disturbed figure; the median
// is printed beside it.
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
double minimum(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

template <class F>
double time_us(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::micro>(t1 - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t loops = 128, slots = 3, rx = 4, samples = 256;
  int reps = 300;
  if (argc >= 5) {
    loops = std::strtoul(argv[1], nullptr, 10);
    slots = std::strtoul(argv[2], nullptr, 10);
    rx = std::strtoul(argv[3], nullptr, 10);
    samples = std::strtoul(argv[4], nullptr, 10);
  }
  if (argc >= 6) reps = std::atoi(argv[5]);
  const std::size_t channels = slots * rx;

  drn::bench::BareFftwRangeDoppler bare(loops, channels, samples);
  // The FFT work alone, both axes contiguous (range on [loop][channel][sample], Doppler on an
  // already transposed [channel][sample][loop] buffer): the floor no layout change can beat.
  const std::size_t total = loops * channels * samples;
  fftwf_complex* buf_a = fftwf_alloc_complex(total);
  fftwf_complex* buf_b = fftwf_alloc_complex(total);
  fftwf_plan contig_range, contig_doppler;
  {
    std::lock_guard<std::mutex> lock(drn::fftw_planner_mutex());
    const int ns = static_cast<int>(samples), nl = static_cast<int>(loops);
    contig_range = fftwf_plan_many_dft(1, &ns, static_cast<int>(loops * channels), buf_a, nullptr, 1, ns, buf_b,
                                       nullptr, 1, ns, FFTW_FORWARD, FFTW_MEASURE);
    contig_doppler = fftwf_plan_many_dft(1, &nl, static_cast<int>(channels * samples), buf_b, nullptr, 1, nl, buf_a,
                                         nullptr, 1, nl, FFTW_FORWARD, FFTW_MEASURE);
  }
  for (std::size_t i = 0; i < total; ++i) buf_a[i][0] = buf_a[i][1] = static_cast<float>(i % 97);

  drn::RangeDopplerConfig cfg;
  cfg.shape = drn::CubeShape{loops, slots, rx, samples};
  cfg.rigor = drn::FftPlanRigor::kMeasure;
  auto plain = drn::make_range_doppler_processor(cfg);  // Hann windows, no clutter removal
  cfg.clutter_removal = true;
  auto clutter = drn::make_range_doppler_processor(cfg);

  drn::FrameCube frame(cfg.shape);
  // ADC-like content: uniform noise over +-2048 LSB (a deterministic LCG, seed fixed).
  std::uint32_t state = 12345u;
  auto next = [&] {
    state = state * 1664525u + 1013904223u;
    return static_cast<float>(state >> 20) - 2048.0f;
  };
  for (std::size_t i = 0; i < frame.size(); ++i) frame.data()[i] = drn::cf32(next(), next());
  drn::RangeDopplerPower power;
  plain->run(frame, power);
  clutter->run(frame, power);
  bare.run();

  std::vector<double> t_bare, t_contig, t_plain, t_clutter, t_range, t_doppler;
  for (int r = 0; r < reps; ++r) {
    t_bare.push_back(time_us([&] { bare.run(); }));
    t_contig.push_back(time_us([&] {
      fftwf_execute(contig_range);
      fftwf_execute(contig_doppler);
    }));
    t_plain.push_back(time_us([&] { plain->run(frame, power); }));
    t_clutter.push_back(time_us([&] { clutter->run(frame, power); }));
    t_range.push_back(time_us([&] { plain->range_stage(frame); }));
    t_doppler.push_back(time_us([&] { plain->doppler_stage(power); }));
  }
  const double b = minimum(t_bare), bm = median(t_bare);
  std::printf("cube %zu loops x %zu virtual x %zu samples, %d reps: min (median) us, ratio to bare min (median)\n",
              loops, channels, samples, reps);
  auto row = [&](const char* name, const std::vector<double>& t) {
    std::printf("%-44s %9.1f (%9.1f)  %.2fx (%.2fx)\n", name, minimum(t), median(t), minimum(t) / b, median(t) / bm);
  };
  row("bare FFTW range + strided Doppler", t_bare);
  row("bare FFTW, both axes contiguous (FFT floor)", t_contig);
  row("drn run, Hann, no clutter removal", t_plain);
  row("drn run, Hann, clutter removal", t_clutter);
  row("  range stage (window copy + FFT)", t_range);
  row("  Doppler stage (transpose, FFT, |X|^2 sum)", t_doppler);

  // Per-detection angle work on an AWR1843BOOST array (TX0, TX2, TX1): TDM velocity disambiguation
  // (3 hypotheses) + azimuth FFT (64) with Newton refinement + elevation.
  if (slots == 3 && rx == 4) {
    drn::RadarConfig radar;
    drn::ProfileConfig p;
    radar.profiles = {p};
    for (int m = 0; m < 3; ++m) {
      drn::ChirpConfig ch;
      ch.start_idx = ch.end_idx = m;
      ch.tx_mask = (m == 0 ? 1u : m == 1 ? 4u : 2u);
      radar.chirps.push_back(ch);
    }
    radar.frame.chirp_end_idx = 2;
    radar.geometry = drn::board_geometry("awr1843boost", 3, 4);
    const auto array = drn::make_virtual_array(radar);
    drn::TdmCompensator tdm(radar, array);
    drn::AngleFftEstimator angle(array);
    std::vector<drn::cf32> snap(12), comp(12);
    std::vector<double> t_det;
    double sink = 0.0;
    for (int r = 0; r < reps; ++r) {
      plain->cube().snapshot(static_cast<std::size_t>(r) % plain->range_bins(), 5, snap);
      t_det.push_back(time_us([&] {
        for (int k = 0; k < 100; ++k) {
          const auto h = tdm.resolve(snap, 1.0 + 0.01 * k, comp);
          sink += angle.estimate(comp).u_h + h.score;
        }
      }) / 100.0);
    }
    std::printf("%-44s %9.2f (%9.2f) us per detection%s\n", "TDM resolve + angle estimate", minimum(t_det),
                median(t_det), sink == 12345.0 ? " " : "");
  }
  {
    std::lock_guard<std::mutex> lock(drn::fftw_planner_mutex());
    fftwf_destroy_plan(contig_range);
    fftwf_destroy_plan(contig_doppler);
  }
  fftwf_free(buf_a);
  fftwf_free(buf_b);
  return 0;
}
