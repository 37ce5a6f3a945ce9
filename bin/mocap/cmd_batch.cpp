// SPDX-License-Identifier: MIT
// mocap batch JOB.json [-j N] [--log LOG.jsonl] [--dry-run] [--shard I/N]
// Runs the tasks of a job file (README "mocap batch"), each as its own `mocap ...` process.
// JOB.json:
//   {"tasks": [
//      {"command": "convert", "input": "a.bvh", "output": "a.glb", "options": ["--fps", "30"]},
//      {"args": ["retarget", "a.bvh", "--to", "t.bvh", "-o", "a_t.bvh"], "inputs": ["a.bvh", "t.bvh"],
//       "outputs": ["a_t.bvh"]}]}
// Relative paths are relative to the job file's folder, where every task runs.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "batch.h"
#include "cli_common.h"
#include "command.h"
#include "mocap/base/file_io.h"
#include "mocap/base/json_document.h"

namespace mocap::cli {
namespace {

struct BatchArgs {
  std::string job;
  int jobs = 0;
  std::string log;
  bool dry_run = false;
  std::string shard;
};

// A list of strings at `pointer`, or an error there.
bool StringList(const JsonDocument& value, const std::string& file, const std::string& pointer,
                std::vector<std::string>& out, mocap::Diagnostics& d) {
  if (!value.is_array()) {
    d.Error(mocap::DiagCode::kBatchJob, mocap::SourceLocation::Json(file, pointer), "expected an array of strings");
    return false;
  }
  for (size_t i = 0; i < value.size(); ++i) {
    if (!value[i].is_string()) {
      d.Error(mocap::DiagCode::kBatchJob, mocap::SourceLocation::Json(file, pointer + "/" + std::to_string(i)),
              "expected a string");
      return false;
    }
    out.push_back(value[i].get<std::string>());
  }
  return true;
}

// The arguments of the short form {"command", "input", "output", "options"}: convert takes
// IN OUT; the commands that write with -o (retarget, skin, scape eval ...) take IN -o OUT.
std::vector<std::string> ShortFormArgs(const std::string& command, const std::string& input, const std::string& output,
                                       const std::vector<std::string>& options) {
  std::vector<std::string> args = {command, input};
  if (command == "convert") {
    args.push_back(output);
  } else {
    args.insert(args.end(), {"-o", output});
  }
  args.insert(args.end(), options.begin(), options.end());
  return args;
}

std::optional<BatchTask> ParseTask(const JsonDocument& t, const std::string& file, const std::string& at,
                                   mocap::Diagnostics& d) {
  if (!t.is_object()) {
    d.Error(mocap::DiagCode::kBatchJob, mocap::SourceLocation::Json(file, at), "expected a task object");
    return std::nullopt;
  }
  BatchTask task;
  if (t.contains("args")) {
    if (!StringList(t["args"], file, at + "/args", task.args, d)) return std::nullopt;
    if (task.args.empty()) {
      d.Error(mocap::DiagCode::kBatchJob, mocap::SourceLocation::Json(file, at + "/args"), "no command");
      return std::nullopt;
    }
    if (t.contains("inputs") && !StringList(t["inputs"], file, at + "/inputs", task.inputs, d)) return std::nullopt;
    if (t.contains("outputs") && !StringList(t["outputs"], file, at + "/outputs", task.outputs, d)) return std::nullopt;
    return task;
  }
  for (const char* member : {"command", "input", "output"}) {
    if (!t.contains(member) || !t[member].is_string()) {
      d.Error(mocap::DiagCode::kBatchJob, mocap::SourceLocation::Json(file, at + "/" + member),
              std::string("expected \"") + member + "\" (a string), or the task as \"args\"");
      return std::nullopt;
    }
  }
  std::vector<std::string> options;
  if (t.contains("options") && !StringList(t["options"], file, at + "/options", options, d)) return std::nullopt;
  const std::string input = t["input"].get<std::string>(), output = t["output"].get<std::string>();
  task.args = ShortFormArgs(t["command"].get<std::string>(), input, output, options);
  task.inputs = {input};
  task.outputs = {output};
  return task;
}

std::optional<std::vector<BatchTask>> ReadJob(const std::string& path, mocap::Diagnostics& d) {
  const std::optional<std::string> text = mocap::ReadFileBytes(path, 256ull << 20, d);
  if (!text) return std::nullopt;
  const std::optional<JsonDocument> doc = mocap::ParseJsonObject(*text, path, mocap::DiagCode::kBatchJob, d);
  if (!doc) return std::nullopt;
  if (!doc->contains("tasks") || !(*doc)["tasks"].is_array()) {
    d.Error(mocap::DiagCode::kBatchJob, mocap::SourceLocation::Json(path, "/tasks"), "expected \"tasks\": [...]");
    return std::nullopt;
  }
  std::vector<BatchTask> tasks;
  const JsonDocument& list = (*doc)["tasks"];
  for (size_t i = 0; i < list.size(); ++i) {
    std::optional<BatchTask> task = ParseTask(list[i], path, "/tasks/" + std::to_string(i), d);
    if (!task) return std::nullopt;
    tasks.push_back(std::move(*task));
  }
  return tasks;
}

int RunBatchCommand(const BatchArgs& args) {
  BatchOptions options;
  options.jobs = args.jobs;
  options.log_path = args.log;
  options.dry_run = args.dry_run;
  if (std::string error; !args.shard.empty() && !ParseShard(args.shard, options.shard, options.shard_count, error)) {
    return UsageError("batch", error);
  }
  if (args.jobs < 0) return UsageError("batch", "-j must be 0 (one per core) or more");
  mocap::Diagnostics d;
  const std::optional<std::vector<BatchTask>> tasks = ReadJob(args.job, d);
  PrintDiagnostics(d);
  if (!tasks) return ExitCodeFor(d);
  options.base_dir = std::filesystem::absolute(args.job).parent_path().string();
  // The log is named from where the command runs, the tasks from the job's folder.
  if (!options.log_path.empty()) options.log_path = std::filesystem::absolute(options.log_path).string();
  return RunBatch(*tasks, options);
}

void SetupBatch(CLI::App& app, int& exit_code) {
  auto [cmd, args] = AddSubcommand<BatchArgs>(app, "batch",
      "Run the tasks of a job file in parallel, one process each (resumable with --log; --shard for farms)",
      exit_code, RunBatchCommand);
  cmd->add_option("JOB", args->job, "Job file: {\"tasks\": [{\"command\", \"input\", \"output\", \"options\"} | "
                                    "{\"args\", \"inputs\", \"outputs\"}, ...]}")->required();
  cmd->add_option("-j,--jobs", args->jobs, "Tasks at once (default 0: one per core)");
  cmd->add_option("--log", args->log, "JSON-lines log, appended; tasks already done as logged are skipped");
  cmd->add_flag("--dry-run", args->dry_run, "Print which tasks would run or be skipped; run nothing");
  cmd->add_option("--shard", args->shard, "I/N: run only the tasks k with k mod N == I (a farm's array task I)");
}

MOCAP_REGISTER_COMMAND(95, SetupBatch);

}  // namespace
}  // namespace mocap::cli
