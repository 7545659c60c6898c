#pragma once
// Large sample vectors (a 1e6-row log's columns, 8 MB each) in transparent huge pages.
//
// The kernel faults an untouched anonymous buffer in page by page on first write: 2048 faults of
// 4 KiB for 8 MB, each a trap, a zeroed page and a page-table update. Advised with
// madvise(MADV_HUGEPAGE) before it is written, it faults in 2 MiB pages (4 faults for 8 MB) where
// the kernel's THP mode is "madvise" or "always" ("never": nothing changes). On the 1e6-row
// friction fit that is ~0.2 s of its ~0.65 s of CPU (reports/benchmarks.md, section 3).
// Only the 2 MiB-aligned interior of a buffer can be advised (reserve_huge adds slack for that).
#include <cstddef>
#include <vector>

namespace teletune {

/// madvise(MADV_HUGEPAGE) over the 2 MiB-aligned interior of [p, p + bytes); a no-op when that
/// interior is empty, where MADV_HUGEPAGE does not exist, or when the kernel refuses (advice only).
void advise_huge_pages(void* p, std::size_t bytes) noexcept;

/// v.reserve(n), with the new storage advised for huge pages before anything is written to it
/// (call it on an empty or small vector: what is already stored is copied before the advice).
/// From 2 MiB on, 2 MiB more are reserved: malloc does not align large blocks to 2 MiB, and the
/// slack (address space only: never written, never faulted in) makes the advised interior reach
/// past the n-th element, so only the head before the first 2 MiB boundary stays in 4 KiB pages.
template <class T>
void reserve_huge(std::vector<T>& v, std::size_t n) {
  if (n <= v.capacity()) return;
  constexpr std::size_t kSlack = (std::size_t{2} << 20) / sizeof(T);
  if (n < kSlack) {
    v.reserve(n);
    return;
  }
  v.reserve(n + kSlack);
  advise_huge_pages(v.data(), v.capacity() * sizeof(T));
}

}  // namespace teletune
