// teletune/core/memory.hpp: huge-page advice for large sample vectors (issue 15, friction speed).
#include <sys/mman.h>

#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "teletune/core/memory.hpp"

namespace {

constexpr std::size_t kHuge = std::size_t{2} << 20;

// The VmFlags of the mapping of /proc/self/smaps that holds address a ("" if none).
std::string vm_flags_of(std::uintptr_t a) {
  std::ifstream f("/proc/self/smaps");
  std::string line;
  bool in = false;
  while (std::getline(f, line)) {
    std::uintptr_t lo = 0, hi = 0;
    char dash = 0;
    std::istringstream s(line);
    if (line.find('-') != std::string::npos && (s >> std::hex >> lo >> dash >> hi) && dash == '-' &&
        line.find(':') > line.find(' ')) {
      in = a >= lo && a < hi;
      continue;
    }
    if (in && line.rfind("VmFlags:", 0) == 0) return line;
  }
  return "";
}

}  // namespace

TEST(Memory, ReserveHugeKeepsContentsAndAddsSlackOnlyWhenLarge) {
  std::vector<double> small{1, 2, 3};
  teletune::reserve_huge(small, 100);
  EXPECT_EQ(small.capacity(), 100u);  // under 2 MiB: a plain reserve
  EXPECT_EQ(small, (std::vector<double>{1, 2, 3}));
  std::vector<double> big{4, 5};
  const std::size_t n = 1000000;  // 8 MB
  teletune::reserve_huge(big, n);
  EXPECT_GE(big.capacity(), n + kHuge / sizeof(double));
  EXPECT_EQ(big, (std::vector<double>{4, 5}));
  const std::size_t cap = big.capacity();
  teletune::reserve_huge(big, n);  // already large enough: unchanged
  EXPECT_EQ(big.capacity(), cap);
  for (std::size_t i = 0; i < n; ++i) big.push_back(static_cast<double>(i));
  EXPECT_EQ(big.capacity(), cap);  // no reallocation while filling
  EXPECT_EQ(big[2 + 123456], 123456.0);
}

TEST(Memory, AdviceMarksTheAlignedInteriorOfAMapping) {
  teletune::advise_huge_pages(nullptr, 1u << 30);  // no-op
  // A 10 MiB anonymous mapping, advised from an unaligned start: its 2 MiB-aligned interior carries
  // the kernel's "hg" flag (MADV_HUGEPAGE), whatever the THP mode.
  const std::size_t len = 10 * kHuge / 2;
  void* m = ::mmap(nullptr, len, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(m, MAP_FAILED);
  const auto a = reinterpret_cast<std::uintptr_t>(m);
  const std::uintptr_t inner = ((a + 16 + kHuge - 1) & ~(kHuge - 1)) + 4096;
  EXPECT_EQ(vm_flags_of(inner).find(" hg"), std::string::npos) << vm_flags_of(inner);
  teletune::advise_huge_pages(reinterpret_cast<void*>(a + 16), len - 16);
#ifdef MADV_HUGEPAGE
  EXPECT_NE(vm_flags_of(inner).find(" hg"), std::string::npos) << vm_flags_of(inner);
#endif
  // Too small for a whole aligned 2 MiB page: left alone.
  void* s = ::mmap(nullptr, kHuge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(s, MAP_FAILED);
  teletune::advise_huge_pages(static_cast<char*>(s) + 16, kHuge - 32);
  EXPECT_EQ(vm_flags_of(reinterpret_cast<std::uintptr_t>(s) + 4096).find(" hg"), std::string::npos);
  ::munmap(m, len);
  ::munmap(s, kHuge);
}
