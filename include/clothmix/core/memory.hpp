#pragma once
// The process's allocator, set for the simulator's pattern of use: every step allocates and frees
// the same large temporaries (a few MB each at 128×128: the self-collision searches' boxes and
// pairs, the solver's vectors). With glibc's defaults a block that large is mapped fresh from the
// kernel on each allocation and unmapped when freed, so every step pays a page fault per 4 KiB
// it touches again (docs/simulation.md, Performance, "2026-12-25 (afternoon)").

namespace clothmix {

/// Keeps freed memory in the process for reuse: blocks up to 32 MiB (glibc's largest setting)
/// come from the heap instead of fresh mappings, and up to 1 GiB of free heap is kept rather than
/// handed back. For front ends that run simulations (the CLI, the benchmarks); a process that
/// embeds the library decides for itself. Returns false where the allocator offers no such
/// settings (not glibc) or refuses them.
bool keep_freed_memory();

}  // namespace clothmix
