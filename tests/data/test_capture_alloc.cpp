// The per-frame path allocates nothing: read_frame reuses the reader's buffer and the caller's
// FrameCube, write_frame the writer's. Counted with a replaced global operator new, so the test
// fails if any reader or writer allocates once the first frame has been read or written.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "drn/data/capture.hpp"
#include "test_capture_util.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, std::align_val_t a) {
  ++g_allocations;
  const std::size_t al = static_cast<std::size_t>(a);
  if (void* p = std::aligned_alloc(al, (n + al - 1) / al * al)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace drn {
namespace {

struct Case {
  const char* file;
  BinLayout layout;
  bool reinterpret;
};

TEST(CaptureHotPath, ReadAndWriteFrameAllocateNothingAfterTheFirstFrame) {
  test::ScratchDir dir("alloc");
  for (const Case c : {Case{"a.bin", BinLayout::kComplex2Lane, false}, Case{"b.bin", BinLayout::kComplex4Lane, false},
                       Case{"c.bin", BinLayout::kReal, false}, Case{"d.npy", BinLayout::kComplex2Lane, false},
                       Case{"e.npy", BinLayout::kComplex2Lane, true}}) {
    const auto cfg = test::small_config(8, 3, 4, 32, c.layout);
    FrameCube frame(cfg.cube_shape());
    for (std::size_t i = 0; i < frame.size(); ++i) frame.samples()[i] = cf32(float(i % 100), c.layout == BinLayout::kReal ? 0.f : 7.f);
    {
      auto w = create_capture(dir / c.file, cfg);
      w->write_frame(frame);
      const long before = g_allocations.load();
      for (int f = 0; f < 5; ++f) w->write_frame(frame);
      EXPECT_EQ(g_allocations.load() - before, 0) << c.file << ": write_frame allocated";
      w->commit();
    }
    CaptureOptions opt;
    opt.reinterpret_unsigned = c.reinterpret;
    auto r = open_capture(dir / c.file, cfg, opt);
    FrameCube out;
    r->read_frame(0, out);
    const long before = g_allocations.load();
    for (std::size_t f = 1; f < r->frame_count(); ++f) r->read_frame(f, out);
    r->read_frame(0, out);
    EXPECT_EQ(g_allocations.load() - before, 0) << c.file << ": read_frame allocated";
    EXPECT_EQ(out.at(7, 2, 3, 31), frame.at(7, 2, 3, 31));
  }
}

}  // namespace
}  // namespace drn
