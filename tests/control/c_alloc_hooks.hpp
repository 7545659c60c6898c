#pragma once
// C-level allocation counter for the real-time tests. Include in exactly ONE translation unit of
// a test executable: it defines malloc, calloc, realloc, free, aligned_alloc, posix_memalign and
// memalign, which then interpose for the whole process (operator new, Eigen's aligned_malloc,
// std::vector, every shared library), and forwards them to glibc's __libc_* entry points (no
// dlsym, which itself calls calloc). A thread-local flag restricts the counting to the calling
// thread's scope:
//   long n; { rt_alloc::Scope s; ...code under test...; n = s.count(); }  EXPECT_EQ(n, 0);
// Under AddressSanitizer (which owns malloc) nothing is defined and rt_alloc::kActive is false:
// the tests that need the counter skip themselves there (the CI's plain build runs them).
#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#if defined(__clang__) && __has_include(<mm_malloc.h>)
// Clang's mm_malloc.h (reached through Eigen) redeclares posix_memalign without noexcept, which
// clang accepts only after glibc's declaration and before a definition: include it first.
#include <mm_malloc.h>
#endif

#if defined(__SANITIZE_ADDRESS__)
#define TELETUNE_RT_ALLOC_HOOKS 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer) || __has_feature(thread_sanitizer)
#define TELETUNE_RT_ALLOC_HOOKS 0
#endif
#endif
#ifndef TELETUNE_RT_ALLOC_HOOKS
#define TELETUNE_RT_ALLOC_HOOKS 1
#endif

namespace rt_alloc {
inline constexpr bool kActive = TELETUNE_RT_ALLOC_HOOKS != 0;
inline thread_local bool counting = false;
inline std::atomic<long> calls{0};  ///< allocations, reallocations and frees while counting
inline void note() noexcept {
  if (counting) calls.fetch_add(1, std::memory_order_relaxed);
}
struct Scope {
  Scope() noexcept {
    calls.store(0);
    counting = true;
  }
  ~Scope() { counting = false; }
  Scope(const Scope&) = delete;
  Scope& operator=(const Scope&) = delete;
  long count() const noexcept { return calls.load(); }
};
}  // namespace rt_alloc

#if TELETUNE_RT_ALLOC_HOOKS
extern "C" {
void* __libc_malloc(std::size_t) noexcept;
void* __libc_calloc(std::size_t, std::size_t) noexcept;
void* __libc_realloc(void*, std::size_t) noexcept;
void __libc_free(void*) noexcept;
void* __libc_memalign(std::size_t, std::size_t) noexcept;
void* memalign(std::size_t, std::size_t) noexcept;

void* malloc(std::size_t n) noexcept {
  rt_alloc::note();
  return __libc_malloc(n);
}
void* calloc(std::size_t count, std::size_t n) noexcept {
  rt_alloc::note();
  return __libc_calloc(count, n);
}
void* realloc(void* p, std::size_t n) noexcept {
  rt_alloc::note();
  return __libc_realloc(p, n);
}
void free(void* p) noexcept {
  if (p) rt_alloc::note();
  __libc_free(p);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) noexcept {
  rt_alloc::note();
  return __libc_memalign(alignment, n);
}
void* memalign(std::size_t alignment, std::size_t n) noexcept {
  rt_alloc::note();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) noexcept {
  rt_alloc::note();
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(alignment, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
}  // extern "C"
#endif
