// SPDX-License-Identifier: MIT
// What `mocap plot` and `mocap preview` share: the PNG output and its checks.
#pragma once

#include <string>

namespace mocap::cli {

// kExitOk when `out` ends in .png (any case); else a usage error (exit 2) saying so.
int CheckPngOutput(const std::string& command, const std::string& out);

// Writes the PNG bytes as one output of the command's transaction (all or nothing) and says so
// on stderr ("mocap COMMAND: wrote OUT", not under --quiet); kExitOk, or prints the diagnostics
// and returns their exit code (kExitIo when `out` cannot be written).
int WritePng(const char* command, const std::string& out, const std::string& png);

}  // namespace mocap::cli
