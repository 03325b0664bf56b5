// A 64-byte-aligned array of trivially copyable T, grown on demand: the packed weights of
// harmodt_infer (infer/gemm.h) and the per-thread panels of the bf16 products (model/bf16_gemm.cc).
// Growing allocates the new storage before it frees the old one, so a failed allocation
// (std::bad_alloc) leaves the buffer as it was.
#pragma once
#include <cstddef>
#include <cstdlib>
#include <limits>
#include <new>
#include <type_traits>
#include <utility>

namespace harmodt::core {

template <typename T>
class AlignedBuffer {
  static_assert(std::is_trivially_copyable_v<T> && 64 % sizeof(T) == 0);

 public:
  static constexpr size_t kAlign = 64;

  AlignedBuffer() = default;
  AlignedBuffer(const AlignedBuffer&) = delete;
  AlignedBuffer& operator=(const AlignedBuffer&) = delete;
  AlignedBuffer(AlignedBuffer&& o) noexcept
      : p_(std::exchange(o.p_, nullptr)), capacity_(std::exchange(o.capacity_, 0)) {}
  AlignedBuffer& operator=(AlignedBuffer&& o) noexcept {
    std::swap(p_, o.p_);
    std::swap(capacity_, o.capacity_);
    return *this;
  }
  ~AlignedBuffer() { std::free(p_); }

  // Room for at least n elements (and at least one cache line), 64-byte aligned. The contents are
  // kept when the room suffices and undefined after a growth.
  T* Reserve(size_t n) {
    if (p_ != nullptr && n <= capacity_) return p_;
    if (n > (std::numeric_limits<size_t>::max() - kAlign) / sizeof(T)) throw std::bad_alloc();
    const size_t bytes = n == 0 ? kAlign : (n * sizeof(T) + kAlign - 1) / kAlign * kAlign;
    T* p = static_cast<T*>(std::aligned_alloc(kAlign, bytes));
    if (p == nullptr) throw std::bad_alloc();
    std::free(p_);
    p_ = p;
    capacity_ = bytes / sizeof(T);
    return p_;
  }

  T* data() { return p_; }
  const T* data() const { return p_; }
  size_t capacity() const { return capacity_; }  // elements; 0 before the first Reserve

 private:
  T* p_ = nullptr;
  size_t capacity_ = 0;
};

}  // namespace harmodt::core
