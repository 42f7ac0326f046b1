// FrameProcessor::process allocates nothing after warm-up. Every heap allocation of the process
// (operator new, FFTW's fftwf_malloc, C code) goes through operator new or malloc & co., which this
// test binary replaces with counting versions (tests/support/counting_allocator.hpp).
#include <gtest/gtest.h>

#include "../support/counting_allocator.hpp"
#include "detection_test_util.hpp"
#include "drn/detection/frame_processor.hpp"

namespace drn {
namespace {

TEST(ZeroAllocation, ProcessAllocatesNothingAfterWarmUp) {
  for (auto kind : {CfarKind::kCellAveraging, CfarKind::kGreatestOf, CfarKind::kSmallestOf, CfarKind::kOrderStatistic}) {
    const RadarConfig radar = test::small_radar(128, 64, {0, 2, 1});
    const std::vector<FrameCube> frames =
        test::point_target_frames(radar, {{40, 1.5, 0.3, 0.1, 0}, {90, -2.0, -0.2, 0.0, 0}, {20, 0.0, 0.0, 0.0, 0}}, 4, -10.0, 1);
    ProcessingOptions opt;
    opt.rigor = FftPlanRigor::kEstimate;
    opt.cfar.kind = kind;
    opt.cfar.pfa = 1e-3;  // plenty of hits, so peak grouping and measurement run many times
    FrameProcessor proc(radar, opt);
    std::vector<Detection> out;
    proc.process(frames[0], out);  // warm-up: sizes the caller's vector
    test::AllocationCounter count;
    std::size_t total = 0;
    for (int rep = 0; rep < 3; ++rep) {
      for (const auto& f : frames) {
        proc.process(f, out);
        total += out.size();
      }
    }
    const long allocations = count.total();
    EXPECT_EQ(allocations, 0) << to_string(kind);
    EXPECT_GE(total, 12 * 3u);
  }
}

// The multi-threaded driver: its helper threads are started by the constructor, so a batch costs no
// thread start and no allocation once `out` has held a batch of this size. (Starting std::threads
// and the per-call error vector allocated on every batch before.)
TEST(ZeroAllocation, ParallelProcessAllocatesNothingAfterWarmUp) {
  const RadarConfig radar = test::small_radar(128, 64, {0, 2, 1});
  const std::vector<FrameCube> frames = test::point_target_frames(radar, {{40, 1.5, 0.3, 0.1, 0}, {90, -2.0, -0.2, 0.0, 0}}, 6, -10.0, 1);
  ProcessingOptions opt;
  opt.rigor = FftPlanRigor::kEstimate;
  opt.cfar.pfa = 1e-3;
  for (std::size_t threads : {2u, 3u}) {
    ParallelFrameProcessor proc(radar, opt, threads);
    std::vector<std::vector<Detection>> out;
    proc.process(frames, out);  // warm-up: sizes out and every out[i]
    // Every worker must have sized its lists: a second warm-up batch in reverse order hands the
    // frames to other workers (each out[i] keeps its capacity whoever fills it).
    std::vector<FrameCube> reversed(frames.rbegin(), frames.rend());
    proc.process(reversed, out);
    std::size_t total = 0;
    long allocations = 0;
    {
      test::AllocationCounter count;
      for (int rep = 0; rep < 3; ++rep) {
        proc.process(frames, out);
        for (const auto& d : out) total += d.size();
      }
      allocations = count.total();
    }
    EXPECT_EQ(allocations, 0) << threads << " threads";
    EXPECT_GE(total, 3 * 2 * frames.size());
  }
}

}  // namespace
}  // namespace drn
