// SPDX-License-Identifier: MIT
// The unit and axis options of every command (see README "Units and axes"): their command-line
// form; what they do is frontend/coordinates.h's.
#include <cstdio>
#include <string>

#include "cli_common.h"

namespace mocap::cli {

int ApplyInputCoordinates(const InputOptions& input, const std::string& path, Motion& motion,
                          mocap::Diagnostics& diagnostics) {
  std::string usage_error;
  const int code = frontend::ApplyInputCoordinates(input.coordinates(), input.coordinates_if_undeclared, path, motion,
                                                   diagnostics, usage_error);
  if (code == kExitUsage) std::fprintf(stderr, "mocap: error: %s\n", usage_error.c_str());
  return code;
}

void OutputCoordinateOptions::Register(CLI::App& command, const std::string& what, bool with_axes) {
  command.add_option("--out-units", units, "Unit of " + what + ": m, cm, mm, in, ft or a number (metres per unit; "
                                                               "default: the input's)");
  if (!with_axes) return;
  command.add_option("--out-up", up, "Up axis of " + what + ": x, y, z, -x, -y or -z (default: the input's)");
  command.add_option("--out-forward", forward, "Forward axis of " + what + " (default: the input's, or the usual one "
                                                                           "for --out-up)");
  command.add_option("--out-handedness", handedness, "Handedness of " + what + ": right or left (default: the input's)");
}

}  // namespace mocap::cli
