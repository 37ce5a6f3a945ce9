// SPDX-License-Identifier: MIT
// Locating the shared fixtures (../shared/data, ../shared/oracles) and the CLI binary.
#pragma once

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <system_error>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace mocap::test {

// MOCAP_SHARED_DIR if set, else the folder beside the source tree.
inline std::filesystem::path SharedDir() {
  if (const char* env = std::getenv("MOCAP_SHARED_DIR"); env && *env) return env;
  return MOCAP_SHARED_DIR_DEFAULT;
}
inline std::filesystem::path SharedData() { return SharedDir() / "data"; }
inline std::filesystem::path SharedOracles() { return SharedDir() / "oracles"; }
inline std::filesystem::path OwnData() { return MOCAP_TEST_DATA_DIR; }
inline std::string CliPath() { return MOCAP_CLI_PATH; }

// Skips the current test when the shared folder is absent (a user's fresh clone).
#define MOCAP_REQUIRE_SHARED()                                                                   \
  do {                                                                                           \
    if (!std::filesystem::exists(::mocap::test::SharedData())) {                                 \
      GTEST_SKIP() << "needs the shared fixtures at " << ::mocap::test::SharedDir()              \
                   << " (set MOCAP_SHARED_DIR)";                                                 \
    }                                                                                            \
  } while (0)

inline std::string ReadText(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// All files below `dir` with extension `ext` (lower case, with dot), sorted.
inline std::vector<std::filesystem::path> FilesWithExtension(const std::filesystem::path& dir, const std::string& ext) {
  std::vector<std::filesystem::path> out;
  if (!std::filesystem::exists(dir)) return out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().extension() == ext) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The folders TempDir made in this test program, removed when the program exits if every test
// in it passed (ctest runs each test in its own process); a failed run keeps them to look at.
class TempDirRegistry {
 public:
  static TempDirRegistry& Get() {
    static TempDirRegistry registry;
    return registry;
  }
  void Add(const std::filesystem::path& dir) {
    if (std::find(dirs_.begin(), dirs_.end(), dir) == dirs_.end()) dirs_.push_back(dir);
  }
  ~TempDirRegistry() {
    // GoogleTest never deletes its UnitTest instance, so it can be asked after main returns.
    const ::testing::UnitTest* unit = ::testing::UnitTest::GetInstance();
    if (unit->Failed()) {
      for (const auto& dir : dirs_) std::fprintf(stderr, "kept for the failed test: %s\n", dir.string().c_str());
      return;
    }
    std::error_code ec;
    for (const auto& dir : dirs_) std::filesystem::remove_all(dir, ec);
  }

 private:
  TempDirRegistry() = default;
  std::vector<std::filesystem::path> dirs_;
};

// A fresh temporary directory for one test, removed at exit (see TempDirRegistry).
inline std::filesystem::path TempDir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("mocap_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  TempDirRegistry::Get().Add(dir);
  return dir;
}

// A fresh temporary directory, removed at the end of the test.
struct TempDirGuard {
  explicit TempDirGuard(const std::string& name) : path(TempDir(name)) {}
  ~TempDirGuard() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  TempDirGuard(const TempDirGuard&) = delete;
  TempDirGuard& operator=(const TempDirGuard&) = delete;
  std::filesystem::path path;
};

// Runs a shell command line, capturing stdout into `out`; returns the exit status.
int RunCommand(const std::string& command, std::string* out = nullptr);

}  // namespace mocap::test

#include <sys/wait.h>

#include <cstdio>

inline int mocap::test::RunCommand(const std::string& command, std::string* out) {
  std::FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return -1;
  std::string text;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) text.append(buf, n);
  const int status = ::pclose(pipe);
  if (out) *out = std::move(text);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}
