// Packed mask bits: one entry's bit, and expanding them into per-entry lane masks, so that the element loops
// over a block of 64 entries are plain selects the compiler vectorises (a shift of a mask word by the loop
// index does not vectorise).
#pragma once
#include <array>
#include <cstdint>
#include <cstring>

#include "harmodt/core/simd.h"

namespace harmodt::masks {

// Bit j of a packed mask row: bit j & 63 of word j >> 6.
inline bool TestBit(const uint64_t* row, int64_t j) { return (row[j >> 6] >> (j & 63)) & 1ull; }
inline void SetBit(uint64_t* row, int64_t j, bool on) {
  const uint64_t bit = 1ull << (j & 63);
  row[j >> 6] = on ? (row[j >> 6] | bit) : (row[j >> 6] & ~bit);
}

// The `cnt` (<= 64) mask bits starting at bit `pos` of `row`, as the low bits of one word (all ones
// when row == nullptr). Reads the next word only when the window crosses into it.
inline uint64_t Window(const uint64_t* row, int64_t pos, int cnt) {
  if (row == nullptr) return ~0ull;
  const int64_t w = pos >> 6;
  const int sh = static_cast<int>(pos & 63);
  uint64_t bits = row[w] >> sh;
  if (sh != 0 && sh + cnt > 64) bits |= row[w + 1] << (64 - sh);
  return bits;
}

// kByteLanes[b][i] = -1 if bit i of b is set, else 0.
inline const std::array<std::array<int32_t, 8>, 256>& ByteLanes() {
  static const auto table = [] {
    std::array<std::array<int32_t, 8>, 256> t{};
    for (int b = 0; b < 256; ++b)
      for (int i = 0; i < 8; ++i) t[b][i] = ((b >> i) & 1) ? -1 : 0;
    return t;
  }();
  return table;
}

// on[i] = -1 where bit i of `bits` is set, 0 elsewhere, for i in [0, 64).
inline void ExpandBits(uint64_t bits, int32_t* on) {
  const auto& t = ByteLanes();
  for (int byte = 0; byte < 8; ++byte) std::memcpy(on + 8 * byte, t[(bits >> (8 * byte)) & 0xFF].data(), 32);
}

}  // namespace harmodt::masks
