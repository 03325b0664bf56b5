// Expanding packed mask bits into per-entry lane masks, so that the element loops over a block of
// 64 entries are plain selects the compiler vectorises (a shift of a mask word by the loop index
// does not vectorise).
#pragma once
#include <array>
#include <cstdint>
#include <cstring>

namespace harmodt::masks {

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
