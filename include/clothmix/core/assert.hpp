#pragma once
// CLOTHMIX_ASSERT(cond, msg): an internal invariant, checked when the build enables
// CLOTHMIX_ASSERT (dev and asan presets); throws InternalError with file:line. Never use it for
// input validation: bad input always throws InputError, in every build.
#include <string>

#include "clothmix/core/error.hpp"

namespace clothmix::detail {
[[noreturn]] void assert_failed(const char* cond, const char* file, int line,
                                const std::string& msg);
}  // namespace clothmix::detail

#if defined(CLOTHMIX_ENABLE_ASSERT)
#define CLOTHMIX_ASSERT(cond, msg)                                                    \
  do {                                                                                \
    if (!(cond)) ::clothmix::detail::assert_failed(#cond, __FILE__, __LINE__, (msg)); \
  } while (false)
#else
#define CLOTHMIX_ASSERT(cond, msg) \
  do {                             \
  } while (false)
#endif
