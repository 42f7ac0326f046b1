#pragma once
// One radar frame of complex baseband ADC samples, in the DCA1000 order (SIGNAL-MODEL.md):
// index (loop, slot, rx, sample), contiguous, sample fastest. Values are in ADC counts (LSB).
#include <complex>
#include <cstddef>
#include <cstdlib>
#include <new>
#include <span>
#include <vector>

namespace drn {

using cf32 = std::complex<float>;

/// Allocator giving 64-byte aligned storage, so FFTW (and AVX-512 loads) get aligned buffers.
template <class T>
struct AlignedAllocator {
  using value_type = T;
  static constexpr std::size_t kAlignment = 64;
  AlignedAllocator() noexcept = default;
  template <class U>
  AlignedAllocator(const AlignedAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) {
    void* p = ::operator new(n * sizeof(T), std::align_val_t{kAlignment});
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t) noexcept { ::operator delete(p, std::align_val_t{kAlignment}); }
  template <class U>
  bool operator==(const AlignedAllocator<U>&) const noexcept { return true; }
};

template <class T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

/// Dimensions of a frame cube.
struct CubeShape {
  std::size_t loops = 0;    ///< chirp loops L per frame
  std::size_t slots = 0;    ///< TDM chirp slots M per loop (chirps of frameCfg)
  std::size_t rx = 0;       ///< enabled receive channels
  std::size_t samples = 0;  ///< ADC samples per chirp
  std::size_t size() const { return loops * slots * rx * samples; }
  bool operator==(const CubeShape&) const = default;
};

/// A frame of ADC samples, (loops, slots, rx, samples), contiguous and 64-byte aligned.
class FrameCube {
 public:
  FrameCube() = default;
  explicit FrameCube(const CubeShape& shape) : shape_(shape), data_(shape.size()) {}

  const CubeShape& shape() const { return shape_; }
  std::size_t size() const { return data_.size(); }
  cf32* data() { return data_.data(); }
  const cf32* data() const { return data_.data(); }
  std::span<cf32> samples() { return {data_.data(), data_.size()}; }
  std::span<const cf32> samples() const { return {data_.data(), data_.size()}; }

  std::size_t index(std::size_t loop, std::size_t slot, std::size_t rx, std::size_t n) const {
    return ((loop * shape_.slots + slot) * shape_.rx + rx) * shape_.samples + n;
  }
  cf32& at(std::size_t loop, std::size_t slot, std::size_t rx, std::size_t n) {
    return data_[index(loop, slot, rx, n)];
  }
  const cf32& at(std::size_t loop, std::size_t slot, std::size_t rx, std::size_t n) const {
    return data_[index(loop, slot, rx, n)];
  }
  /// The Ns samples of one chirp on one receive channel.
  std::span<cf32> chirp(std::size_t loop, std::size_t slot, std::size_t rx) {
    return {data_.data() + index(loop, slot, rx, 0), shape_.samples};
  }
  std::span<const cf32> chirp(std::size_t loop, std::size_t slot, std::size_t rx) const {
    return {data_.data() + index(loop, slot, rx, 0), shape_.samples};
  }
  /// Resize (allocates only when the shape grows); contents are unspecified afterwards.
  void reshape(const CubeShape& shape) {
    shape_ = shape;
    data_.resize(shape.size());
  }

 private:
  CubeShape shape_{};
  AlignedVector<cf32> data_;
};

}  // namespace drn
