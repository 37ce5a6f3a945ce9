// SPDX-License-Identifier: MIT
// Test hook of the output helper (atomic_output.h): makes one write fail or come up short, to
// inject faults into any writer. The CLI reads the same setting from the environment variable
// MOCAP_TEST_WRITE_FAULT="N:KIND" (N counts the write(2) calls of the process from 1, KIND as
// below), read once at the first write.
#pragma once

#include <cstdint>

namespace mocap::testing {

enum class WriteFault : uint8_t {
  kNone,
  kShort,        // the N-th write stores half its bytes; the next one fails with ENOSPC (a disk filling up)
  kShortResume,  // the N-th write stores half its bytes; later writes work (the helper must retry)
  kEnospc,       // the N-th write fails with ENOSPC
  kEio,          // the N-th write fails with EIO
};

// Arms `fault` for the n-th write counted from now (n >= 1); kNone disarms.
void SetWriteFault(uint64_t n, WriteFault fault);
// write(2) calls made through the helper so far (since the last SetWriteFault).
uint64_t WriteCallCount();

}  // namespace mocap::testing
