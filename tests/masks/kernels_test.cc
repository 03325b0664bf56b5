// The masked kernels: AddMasked adds a source into a destination only where the task's bit is set.
#include "harmodt/masks/kernels.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdint>

namespace harmodt::masks {
namespace {

TEST(Kernels, AddMaskedAddsOnlyWhereTheBitIsSet) {
  auto src = torch::tensor({1.0f, 2.0f, 3.0f, 4.0f, 5.0f});
  auto dst = torch::tensor({10.0f, 20.0f, 30.0f, 40.0f, 50.0f});
  const uint64_t row[1] = {0b10110ull << 3};  // bits 4, 5, 7 set; offset 3 -> entries 1, 2, 4
  AddMasked(src, row, 3, dst);
  EXPECT_TRUE(torch::equal(dst, torch::tensor({10.0f, 22.0f, 33.0f, 40.0f, 55.0f})));
}

}  // namespace
}  // namespace harmodt::masks
