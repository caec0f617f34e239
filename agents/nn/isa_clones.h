// MNEMO_ISA_CLONES: compile a plain loop once per x86-64 ISA level (AVX-512F, AVX2, baseline),
// dispatched by an ifunc resolver at load time (GCC on x86-64 with glibc), because the project is
// built for the baseline ISA. Elsewhere, and in the sanitizer builds (MNEMO_NO_ISA_CLONES, set by
// agents/CMakeLists.txt: the instrumented resolver crashed ThreadSanitizer), the plain loop.
// Used by agents/nn/elementwise.cc and agents/mnemo/selection_loops.cc, both compiled with
// -ffp-contract=off so that every level gives the same bits.
#pragma once

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && \
    !defined(MNEMO_NO_ISA_CLONES)
#define MNEMO_ISA_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define MNEMO_ISA_CLONES
#endif
