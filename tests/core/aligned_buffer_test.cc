// core::AlignedBuffer (core/aligned_buffer.h): 64-byte alignment, reuse while the room suffices,
// and a failed growth that leaves the buffer, its storage and its contents as they were.
#include "harmodt/core/aligned_buffer.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <new>
#include <utility>

namespace harmodt::core {
namespace {

bool Aligned(const void* p) { return reinterpret_cast<std::uintptr_t>(p) % 64 == 0; }

TEST(AlignedBuffer, GrowsAlignedAndKeepsItsStorageWhileTheRoomSuffices) {
  AlignedBuffer<float> b;
  EXPECT_EQ(b.data(), nullptr);
  EXPECT_EQ(b.capacity(), 0u);
  float* p0 = b.Reserve(0);
  ASSERT_NE(p0, nullptr);
  EXPECT_TRUE(Aligned(p0));
  EXPECT_EQ(b.capacity(), 16u);  // one cache line
  float* p = b.Reserve(17);
  EXPECT_TRUE(Aligned(p));
  EXPECT_EQ(b.capacity(), 32u);  // rounded up to whole cache lines
  for (int i = 0; i < 32; ++i) p[i] = float(i);
  EXPECT_EQ(b.Reserve(32), p);
  EXPECT_EQ(b.Reserve(5), p);
  EXPECT_EQ(p[31], 31.0f);
}

TEST(AlignedBuffer, AFailedGrowthLeavesTheBufferAsItWas) {
  AlignedBuffer<uint32_t> b;
  uint32_t* p = b.Reserve(40);
  for (int i = 0; i < 40; ++i) p[i] = 7u * i;
  const size_t cap = b.capacity();
  // 2^61 elements (2^63 bytes) cannot be allocated; SIZE_MAX elements overflow the byte count.
  for (size_t n : {size_t(1) << 61, std::numeric_limits<size_t>::max()}) {
    EXPECT_THROW(b.Reserve(n), std::bad_alloc) << n;
    EXPECT_EQ(b.data(), p);
    EXPECT_EQ(b.capacity(), cap);
    EXPECT_EQ(b.Reserve(40), p);  // still the old storage, not a null one
  }
  for (int i = 0; i < 40; ++i) ASSERT_EQ(p[i], 7u * i);
}

TEST(AlignedBuffer, AMoveHandsTheStorageOver) {
  AlignedBuffer<float> a;
  float* p = a.Reserve(100);
  AlignedBuffer<float> b(std::move(a));
  EXPECT_EQ(b.data(), p);
  EXPECT_EQ(a.data(), nullptr);  // the moved-from state is part of the contract
  EXPECT_EQ(a.capacity(), 0u);
  AlignedBuffer<float> c;
  c.Reserve(1);
  c = std::move(b);
  EXPECT_EQ(c.data(), p);
  EXPECT_GE(c.capacity(), 100u);
}

}  // namespace
}  // namespace harmodt::core
