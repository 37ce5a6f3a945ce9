// SPDX-License-Identifier: MIT
// The stable exit-code classes of the suite (README "Exit codes"): what the CLI exits with and
// which mocapkit.Error subclass Python raises.
#pragma once

#include "mocap/base/diagnostics.h"

namespace mocap::frontend {

enum ExitCode : int {
  kExitOk = 0,         // success
  kExitFailure = 1,    // validation or conformance failure (e.g. diff over tolerance)
  kExitUsage = 2,      // bad command line or option value
  kExitBadInput = 3,   // input file malformed
  kExitIo = 4,         // file cannot be read or written
};

// kExitOk when there is no error; kExitIo when an error is an I/O error (kIo); kExitFailure
// when every error is a refused lossy conversion (kLossy or kUnits, from --strict); else
// kExitBadInput.
int ExitCodeFor(const Diagnostics& diagnostics);

}  // namespace mocap::frontend
