// SPDX-License-Identifier: MIT
// A fresh temporary folder for one test, removed when the test ends.
#pragma once

#include <filesystem>
#include <string>
#include <system_error>

#include "test_data.h"

namespace mocap::test {

struct ScratchDir {
  explicit ScratchDir(const std::string& name) : path(TempDir(name)) {}
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  std::filesystem::path path;
};

}  // namespace mocap::test
