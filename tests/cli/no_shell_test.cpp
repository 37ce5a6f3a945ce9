// SPDX-License-Identifier: MIT
// No file name can reach a shell: the mocap binary links none of system, popen, wordexp, the
// exec family or posix_spawn. Listed with nm: the binary's dynamic imports and symbol table,
// and the undefined symbols of its own objects (bin/mocap's and the project's static
// libraries). The objects matter under a sanitizer: its runtime, linked into the binary,
// defines interceptors of these very names, so the binary's table cannot tell a call.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>

#include "cli_run.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

// The toolchain's nm (CMAKE_NM), else the first nm, llvm-nm or gcc-nm on PATH.
std::string FindNm() {
  if (fs::exists(MOCAP_NM_PATH)) return MOCAP_NM_PATH;
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    for (const char* name : {"nm", "llvm-nm", "gcc-nm"}) {
      if (fs::exists(fs::path(dir) / name)) return (fs::path(dir) / name).string();
    }
  }
  return {};
}

// Symbol names (versions such as "@GLIBC_2.2.5" dropped) from `nm` output lines.
std::set<std::string> SymbolNames(const std::string& nm_output) {
  std::set<std::string> names;
  std::stringstream lines(nm_output);
  std::string line;
  while (std::getline(lines, line)) {
    const size_t space = line.find_last_of(' ');
    std::string name = space == std::string::npos ? line : line.substr(space + 1);
    name = name.substr(0, name.find('@'));
    if (!name.empty()) names.insert(name);
  }
  return names;
}

// The undefined symbols of the objects the binary is linked from.
std::set<std::string> ObjectImports(const std::string& nm) {
  std::set<std::string> names;
  const fs::path build = MOCAP_BUILD_DIR;
  for (const auto& e : fs::recursive_directory_iterator(build)) {
    const std::string p = e.path().string();
    const std::string rel = fs::relative(e.path(), build).string();
    const bool own_library = e.path().extension() == ".a" && rel.rfind("tests", 0) != 0 && rel.rfind("fuzz", 0) != 0;
    const bool cli_object = e.path().extension() == ".o" && rel.rfind("bin/CMakeFiles/mocap.dir/", 0) == 0;
    if (!e.is_regular_file() || (!own_library && !cli_object)) continue;
    std::string out;
    EXPECT_EQ(RunCommand(ShellQuote(nm) + " -u " + ShellQuote(p), &out), 0) << p;
    names.merge(SymbolNames(out));
  }
  return names;
}

TEST(CliNoShell, BinaryLinksNoShellOrProcessSpawning) {
  const std::string nm = FindNm();
  ASSERT_FALSE(nm.empty()) << "no nm found (CMAKE_NM " << MOCAP_NM_PATH << ", PATH)";
  std::string dynamic, table;
  ASSERT_EQ(RunCommand(ShellQuote(nm) + " -D " + ShellQuote(CliPath()), &dynamic), 0);
  // A stripped binary has no symbol table: nm then fails, and the dynamic symbols are all.
  (void)RunCommand(ShellQuote(nm) + " " + ShellQuote(CliPath()) + " 2>/dev/null", &table);
  std::set<std::string> names = SymbolNames(dynamic);
  names.merge(SymbolNames(table));
  const bool sanitized = names.count("__asan_init") || names.count("__ubsan_handle_builtin_unreachable");
  if (sanitized) names.clear();  // the runtime's interceptors define the banned names; the objects tell
  names.merge(ObjectImports(nm));
  // The listing is real: symbols the output helper is known to use are in it.
  ASSERT_TRUE(names.count("rename") && names.count("fsync")) << nm << " listed " << names.size() << " symbols";
  for (const char* banned : {"system", "popen", "wordexp", "execl", "execle", "execlp", "execv", "execve", "execvp",
                             "execvpe", "execveat", "fexecve", "posix_spawn", "posix_spawnp"}) {
    EXPECT_EQ(names.count(banned), 0u) << banned << " is linked into " << CliPath();
  }
}

}  // namespace
}  // namespace mocap::test
