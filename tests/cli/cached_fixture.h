// SPDX-License-Identifier: MIT
// A folder of test inputs made once per build for every test process that asks for it. ctest
// runs each test in its own process, and some inputs (the SCAPE training sets and model) take
// seconds to make, minutes under the sanitizers. The first caller makes the folder under an
// exclusive lock (parallel callers wait for it) at MOCAP_BUILD_DIR/test_fixtures/NAME; later
// callers reuse it while the stamp (the mocap binary's size and modification time) is the one it
// was made with. Tests must treat the folder as read-only and write their outputs elsewhere.
#pragma once

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "cli_run.h"

namespace mocap::test {

// The folder NAME, made by `make` (given the empty folder; true on success) unless a folder made
// with the current stamp is there. Empty when `make` failed (nothing is kept then).
inline std::filesystem::path CachedFixture(const std::string& name,
                                           const std::function<bool(const std::filesystem::path&)>& make) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(MOCAP_BUILD_DIR) / "test_fixtures";
  const fs::path dir = root / name, stamp_file = root / (name + ".stamp");
  std::error_code ec;
  fs::create_directories(root, ec);
  const auto tool_time = fs::last_write_time(CliPath(), ec).time_since_epoch().count();
  const std::string stamp = std::to_string(fs::file_size(CliPath(), ec)) + " " + std::to_string(tool_time);
  const int lock = ::open((root / (name + ".lock")).c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
  if (lock >= 0) ::flock(lock, LOCK_EX);
  if (ReadText(stamp_file) != stamp || !fs::is_directory(dir)) {
    fs::remove(stamp_file, ec);
    fs::remove_all(dir, ec);
    fs::create_directories(dir, ec);
    if (make(dir)) {
      std::ofstream(stamp_file, std::ios::binary) << stamp;
    } else {
      fs::remove_all(dir, ec);
    }
  }
  const bool made = ReadText(stamp_file) == stamp;
  if (lock >= 0) ::close(lock);  // releases the lock
  return made ? dir : fs::path();
}

}  // namespace mocap::test
