// Test helper: skip a test of the bf16 products (train.precision = bf16) on a CPU without
// AVX512_BF16, where they are refused.
#pragma once
#include <gtest/gtest.h>

#include "harmodt/model/bf16_gemm.h"

#define HARMODT_SKIP_WITHOUT_BF16() \
  if (!::harmodt::model::HasBf16Products()) GTEST_SKIP() << "this CPU has no AVX512_BF16"
