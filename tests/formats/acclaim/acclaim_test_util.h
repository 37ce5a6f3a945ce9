// SPDX-License-Identifier: MIT
// Checks shared by the ASF and AMC reader tests.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>

#include "mocap/base/diagnostics.h"

namespace mocap::formats::test_util {

// Success when `d` holds a diagnostic `code` of `severity` on `line`; else lists what it holds.
inline ::testing::AssertionResult HasDiag(const Diagnostics& d, DiagCode code, uint32_t line, Severity severity) {
  for (const Diagnostic& x : d.items()) {
    if (x.code == code && x.where.line == line && x.severity == severity) return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "no " << CodeTag(code) << " on line " << line << "; got:\n" << d.FormatAll();
}

}  // namespace mocap::formats::test_util
