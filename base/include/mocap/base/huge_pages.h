// SPDX-License-Identifier: MIT
// A hint for large buffers that are written once, whole (file bytes, parsed values).
#pragma once

#include <cstddef>

namespace mocap {

// Asks the kernel to back the whole 2 MiB pages inside [data, data + bytes) with huge pages
// (madvise MADV_HUGEPAGE on Linux; a hint: nothing changes where transparent huge pages are
// off, or for a range without a whole huge page). Touching fresh memory costs a page fault per
// 4 KiB page, which on a VM costs more than the writing: 57 MB of BVH motion values took 130 ms
// in 4 KiB pages and 6 ms in huge pages (2-core VM, THP "madvise").
void AdviseHugePages(const void* data, size_t bytes);

}  // namespace mocap
