// Vectorised element loops: built for AVX-512, AVX2 and the baseline, picked at load time. Files that
// use it compile with -ffp-contract=off (CMakeLists.txt HARMODT_KERNEL_SOURCES), so every version
// rounds like the scalar formula and results do not depend on the CPU.
#pragma once

#define HARMODT_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
