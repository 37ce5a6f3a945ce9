// SPDX-License-Identifier: MIT
// Subcommand registry of the `mocap` CLI. Each subcommand lives in its own cmd_<name>.cpp and
// registers itself with MOCAP_REGISTER_COMMAND, so adding a command touches no other file.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

#include "mocap/frontend/exit_codes.h"

namespace mocap::cli {

// Stable exit codes (documented in README.md), shared with the Python package.
using frontend::ExitCode;
using frontend::kExitBadInput;
using frontend::kExitFailure;
using frontend::kExitIo;
using frontend::kExitOk;
using frontend::kExitUsage;

// A subcommand adds itself to `app` and stores the exit code of its run in `exit_code`.
using CommandSetup = std::function<void(CLI::App& app, int& exit_code)>;

struct CommandEntry {
  int order;  // position in --help
  CommandSetup setup;
};

std::vector<CommandEntry>& CommandRegistry();

// The arguments of this run of the CLI as given (argv), for commands that pass some of them on
// (convert --batch).
const std::vector<std::string>& CommandLine();

struct CommandRegistrar {
  CommandRegistrar(int order, CommandSetup setup) { CommandRegistry().push_back({order, std::move(setup)}); }
};

#define MOCAP_CLI_CONCAT_INNER(a, b) a##b
#define MOCAP_CLI_CONCAT(a, b) MOCAP_CLI_CONCAT_INNER(a, b)
#define MOCAP_REGISTER_COMMAND(order, fn) \
  static ::mocap::cli::CommandRegistrar MOCAP_CLI_CONCAT(mocap_command_registrar_, __LINE__)(order, fn)

}  // namespace mocap::cli
