// SPDX-License-Identifier: MIT
// Blender's FBX and glTF importers as an optional oracle: scripts/blender_readback.py run headless
// over a request (see the script for its format), one JSON reading per file. Tests that use it skip
// with a message when `blender` is not on PATH.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "test_data.h"

namespace mocap::test {

inline bool HaveBlender() { return RunCommand("command -v blender >/dev/null 2>&1") == 0; }

#define MOCAP_REQUIRE_BLENDER()                                                                      \
  do {                                                                                               \
    if (!::mocap::test::HaveBlender()) {                                                             \
      GTEST_SKIP() << "needs `blender` on PATH (Debian's blender package): the optional Blender oracle"; \
    }                                                                                                \
  } while (0)

// The readings of `request` (a JSON array of {"file", "times", "vertices"?}); failures are test
// failures (and fewer readings).
inline std::vector<nlohmann::json> ReadWithBlender(const nlohmann::json& request, const std::filesystem::path& dir) {
  const std::filesystem::path request_file = dir / "blender_request.json";
  std::ofstream(request_file) << request.dump();
  std::string out;
  const std::filesystem::path script = std::filesystem::path(MOCAP_SOURCE_DIR) / "scripts" / "blender_readback.py";
  const int rc = RunCommand("blender -b --factory-startup --python-exit-code 3 --python '" + script.string() +
                                "' -- '" + request_file.string() + "' 2>&1",
                            &out);
  EXPECT_EQ(rc, 0) << out.substr(0, 4000);
  std::vector<nlohmann::json> readings;
  std::istringstream lines(out);
  const std::string marker = "MOCAP_BLENDER_READBACK ";
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind(marker, 0) == 0)
      readings.push_back(nlohmann::json::parse(line.substr(marker.size()), nullptr, false));
  }
  EXPECT_EQ(readings.size(), request.size()) << out.substr(0, 4000);
  return readings;
}

}  // namespace mocap::test
