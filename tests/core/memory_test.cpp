#include "clothmix/core/memory.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace clothmix {
namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

// After the call a block of several MB (a step's temporaries at 128×128) comes from the heap, not
// from a fresh mapping, and freeing it keeps it in the process.
TEST(Memory, KeepFreedMemoryServesLargeBlocksFromTheHeap) {
#if defined(__GLIBC__)
  if (kSanitized) GTEST_SKIP() << "the sanitizer's allocator replaces glibc's";
  ASSERT_TRUE(keep_freed_memory());
  const std::size_t size = std::size_t{8} << 20;
  const std::size_t mapped = mallinfo2().hblkhd;
  void* p = std::malloc(size);
  ASSERT_NE(p, nullptr);
  std::memset(p, 1, size);
  EXPECT_EQ(mallinfo2().hblkhd, mapped);  // not mapped on its own
  std::free(p);
  EXPECT_GE(mallinfo2().fordblks, size);  // kept, free, in the heap
#else
  EXPECT_FALSE(keep_freed_memory());
#endif
}

}  // namespace
}  // namespace clothmix
