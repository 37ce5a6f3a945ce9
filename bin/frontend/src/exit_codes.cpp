// SPDX-License-Identifier: MIT
#include "mocap/frontend/exit_codes.h"

namespace mocap::frontend {

int ExitCodeFor(const Diagnostics& diagnostics) {
  if (!diagnostics.HasErrors()) return kExitOk;
  bool all_lossy = true;
  for (const Diagnostic& d : diagnostics.items()) {
    if (d.severity != Severity::kError) continue;
    if (d.code == DiagCode::kIo) return kExitIo;
    // An unknown unit refused under --strict is a refused conversion too.
    if (d.code != DiagCode::kLossy && d.code != DiagCode::kUnits) all_lossy = false;
  }
  return all_lossy ? kExitFailure : kExitBadInput;
}

}  // namespace mocap::frontend
