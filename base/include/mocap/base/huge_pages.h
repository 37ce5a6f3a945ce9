// SPDX-License-Identifier: MIT
// Hints for large buffers that are written once, whole (file bytes, parsed values), and read once.
#pragma once

#include <cstddef>

namespace mocap {

// The size of a huge page (x86-64's 2 MiB), which the hints below work in.
inline constexpr size_t kHugePageBytes = size_t{2} << 20;

// Asks the kernel to back the whole 2 MiB pages inside [data, data + bytes) with huge pages
// (madvise MADV_HUGEPAGE on Linux; a hint: nothing changes where transparent huge pages are
// off, or for a range without a whole huge page). Touching fresh memory costs a page fault per
// 4 KiB page, which on a VM costs more than the writing: 57 MB of BVH motion values took 130 ms
// in 4 KiB pages and 6 ms in huge pages (2-core VM, THP "madvise").
void AdviseHugePages(const void* data, size_t bytes);

// Backs the pages of [data, data + bytes) with memory now, in one call (madvise
// MADV_POPULATE_WRITE, Linux 5.14 on; nothing where the kernel lacks it), instead of one page
// fault per page at the first write. For buffers about to be written whole: reading a 2 MB
// file into place took 6.4 ms with a fault per page and 4.4 ms populated first; 56 MB in huge
// pages took 20-70 ms faulted and 11-16 ms populated (2-core VM). Call after AdviseHugePages.
void PopulateForWriting(void* data, size_t bytes);

// Returns the whole pages inside [data, data + bytes) to the kernel (madvise MADV_DONTNEED on
// Linux; nothing elsewhere): for a large buffer consumed range by range, whose consumed part
// need not stay resident while the rest is read. The released bytes read as zeros afterwards.
void ReleasePages(const void* data, size_t bytes);

}  // namespace mocap
