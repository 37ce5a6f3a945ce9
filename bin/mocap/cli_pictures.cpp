// SPDX-License-Identifier: MIT
#include "cli_pictures.h"

#include <algorithm>
#include <cctype>
#include <cstdio>

#include "cli_common.h"
#include "mocap/base/file_io.h"

namespace mocap::cli {

int CheckPngOutput(const std::string& command, const std::string& out) {
  std::string ext = out.size() >= 4 ? out.substr(out.size() - 4) : "";
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext != ".png") return UsageError(command, "cannot write '" + out + "': the picture is a PNG (use OUT.png)");
  return kExitOk;
}

int WritePng(const char* command, const std::string& out, const std::string& png) {
  mocap::Diagnostics diagnostics;
  if (mocap::WriteFileBytes(out, png, diagnostics)) {
    if (!QuietOutput()) std::fprintf(stderr, "mocap %s: wrote %s\n", command, out.c_str());
    return kExitOk;
  }
  PrintDiagnostics(diagnostics);
  return ExitCodeFor(diagnostics);
}

}  // namespace mocap::cli
