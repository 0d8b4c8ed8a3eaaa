// The instruction-set check of the clothmix tool. The presets build everything for x86-64-v3
// (AVX2 + FMA: the vectorised products of FastICA's whitening and of the re-synthesis run about
// twice as fast as with the x86-64 baseline; docs/conventions.md). This file alone is compiled for
// the baseline, and its constructor runs before main and before any static initialiser of the
// rest of the program, so a CPU without that instruction set gets a message naming the fix
// instead of an illegal-instruction crash.
#include <cstdio>
#include <cstdlib>

#ifdef CLOTHMIX_REQUIRED_ISA
namespace {

__attribute__((constructor(101))) void check_instruction_set() {
  __builtin_cpu_init();
  if (__builtin_cpu_supports(CLOTHMIX_REQUIRED_ISA)) return;
  std::fprintf(stderr,
               "clothmix: this build needs a CPU with the %s instruction set, which this "
               "one lacks; rebuild with -DCLOTHMIX_ARCH=x86-64 (or -DCLOTHMIX_ARCH=native on this "
               "machine)\n",
               CLOTHMIX_REQUIRED_ISA);
  std::_Exit(1);
}

}  // namespace
#endif
