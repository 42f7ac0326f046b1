#pragma once
// The baseline every stage benchmark is read against: the same batched range and Doppler transforms
// as the chain, with no window, no clutter removal and no detection. One fftwf plan per axis, made
// once with FFTW_MEASURE; the Doppler FFT is a strided batched plan over the loop axis.
#include <fftw3.h>

#include <complex>
#include <cstddef>
#include <mutex>

namespace drn::bench {

class BareFftwRangeDoppler {
 public:
  BareFftwRangeDoppler(std::size_t loops, std::size_t channels, std::size_t samples)
      : loops_(loops), channels_(channels), samples_(samples) {
    const std::size_t n = loops * channels * samples;
    in_ = fftwf_alloc_complex(n);
    mid_ = fftwf_alloc_complex(n);
    out_ = fftwf_alloc_complex(n);
    for (std::size_t i = 0; i < n; ++i) {
      in_[i][0] = static_cast<float>((i * 7919) % 4096) - 2048.0f;
      in_[i][1] = static_cast<float>((i * 104729) % 4096) - 2048.0f;
    }
    std::lock_guard<std::mutex> lock(plan_mutex());
    const int ns = static_cast<int>(samples);
    // Range: loops*channels contiguous transforms of length Ns.
    range_ = fftwf_plan_many_dft(1, &ns, static_cast<int>(loops * channels), in_, nullptr, 1, ns, mid_,
                                 nullptr, 1, ns, FFTW_FORWARD, FFTW_MEASURE);
    // Doppler: channels*samples transforms of length L, stride channels*samples, distance 1.
    const int nl = static_cast<int>(loops);
    const int stride = static_cast<int>(channels * samples);
    doppler_ = fftwf_plan_many_dft(1, &nl, stride, mid_, nullptr, stride, 1, out_, nullptr, stride, 1,
                                   FFTW_FORWARD, FFTW_MEASURE);
  }
  ~BareFftwRangeDoppler() {
    std::lock_guard<std::mutex> lock(plan_mutex());
    fftwf_destroy_plan(range_);
    fftwf_destroy_plan(doppler_);
    fftwf_free(in_);
    fftwf_free(mid_);
    fftwf_free(out_);
  }
  BareFftwRangeDoppler(const BareFftwRangeDoppler&) = delete;
  BareFftwRangeDoppler& operator=(const BareFftwRangeDoppler&) = delete;

  void run() {
    fftwf_execute(range_);
    fftwf_execute(doppler_);
  }
  const fftwf_complex* output() const { return out_; }
  std::size_t cube_samples() const { return loops_ * channels_ * samples_; }

 private:
  static std::mutex& plan_mutex() {
    static std::mutex m;
    return m;
  }
  std::size_t loops_, channels_, samples_;
  fftwf_complex* in_ = nullptr;
  fftwf_complex* mid_ = nullptr;
  fftwf_complex* out_ = nullptr;
  fftwf_plan range_ = nullptr;
  fftwf_plan doppler_ = nullptr;
};

}  // namespace drn::bench
