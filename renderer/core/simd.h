// Function multi-versioning for the lane loops that run over a group of paths: a function marked
// ORBITRACE_SIMD_CLONES is compiled three times and the loader picks the widest the CPU runs
// (AVX-512, AVX2, baseline x86-64). The loops are plain lane-independent arithmetic, which the
// compiler vectorises; floating point is built without contraction into FMA (CMakeLists.txt), so
// every clone gives the same bits.
#pragma once

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define ORBITRACE_SIMD_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define ORBITRACE_SIMD_CLONES
#endif
