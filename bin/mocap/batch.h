// SPDX-License-Identifier: MIT
// Many commands of the CLI at once (mocap batch, mocap convert --batch): each task is one
// `mocap ARGS...` run in a process of its own, forked from this one (no shell, no exec: the
// child runs the same CLI entry point), up to N at a time. A task's failure or crash never stops
// the others; the batch exits with the worst task status.
//
// The log (JSON lines, appended and flushed to the disk task by task, so that a killed batch
// keeps what it finished) has one line per task: its index, arguments, input files with their
// SHA-256, outputs, the SHA-256 of its arguments, exit status, time and diagnostics. A task whose
// outputs all exist and whose arguments and input hashes equal those of a successful line of the
// log is skipped (resuming a killed or partly failed batch). Outputs are the tasks' own
// all-or-nothing outputs: a killed task leaves the previous file or nothing.
#pragma once

#include <string>
#include <vector>

namespace mocap::cli {

struct BatchTask {
  std::vector<std::string> args;     // after "mocap": the command and its arguments
  std::vector<std::string> inputs;   // the files it reads (hashed), relative to the base folder
  std::vector<std::string> outputs;  // the files it writes (must exist for a skip); their folders are made
};

struct BatchOptions {
  int jobs = 0;              // tasks at once; 0: one per core
  std::string log_path;      // JSON lines, appended; empty: no log (and no resuming)
  bool dry_run = false;      // print what would run or be skipped, run nothing
  int shard = 0;             // run only the tasks k with k mod shard_count == shard
  int shard_count = 1;
  std::string base_dir;      // the tasks run in this folder (a job file's); empty: the current one
  std::string label = "batch";  // for messages: "batch" or "convert --batch"
};

// Runs `tasks` as BatchOptions says; returns the worst exit status (0 when all succeeded or
// were skipped; 128 + signal for a task killed by one, and for the batch itself on SIGINT or
// SIGTERM, which it passes on to the running tasks).
int RunBatch(const std::vector<BatchTask>& tasks, const BatchOptions& options);

// "I/N" with 0 <= I < N: false with `error` otherwise.
bool ParseShard(const std::string& text, int& shard, int& count, std::string& error);

// The CLI's entry point (main.cpp): what `mocap ARGS...` does, returning its exit code. The
// batch runner calls it in each forked task.
int RunMocap(int argc, char** argv);

}  // namespace mocap::cli
