// SPDX-License-Identifier: MIT
// Runs the built `mocap` binary (MOCAP_CLI_PATH) and captures its exit code, stdout and stderr.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "test_data.h"

namespace mocap::test {

// Single-quotes `s` for /bin/sh.
inline std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}
inline std::string ShellQuote(const std::filesystem::path& p) { return ShellQuote(p.string()); }

struct CliRun {
  int code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

// Runs `mocap <args>` (args already shell-quoted where needed) with no stdin.
inline CliRun RunMocap(const std::string& args) {
  static int counter = 0;
  const std::filesystem::path err_file = std::filesystem::temp_directory_path() /
                                         ("mocap_cli_stderr_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  CliRun run;
  run.code = RunCommand(ShellQuote(CliPath()) + " " + args + " </dev/null 2>" + ShellQuote(err_file), &run.out);
  run.err = ReadText(err_file);
  std::filesystem::remove(err_file);
  return run;
}

// Parses stdout as JSON; a failed parse gives a discarded value (check is_discarded()).
inline nlohmann::json ParseJson(const std::string& text) { return nlohmann::json::parse(text, nullptr, false); }


inline std::filesystem::path CliData(const std::string& name) { return OwnData() / "cli" / name; }

}  // namespace mocap::test
