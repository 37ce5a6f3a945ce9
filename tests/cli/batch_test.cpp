// SPDX-License-Identifier: MIT
// mocap batch and mocap convert --batch: every task run once in its own process, a failure that
// stops nothing, the log, resuming after a failure or a kill, shards.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "cli_run.h"
#include "mocap/base/sha256.h"
#include "test_data.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::vector<json> LogLines(const fs::path& log) {
  std::vector<json> out;
  std::ifstream in(log);
  for (std::string line; std::getline(in, line);) {
    out.push_back(json::parse(line, nullptr, false));
    EXPECT_FALSE(out.back().is_discarded()) << line;
  }
  return out;
}

// Walks of 1..n seconds in dir/in, and a job converting each to dir/out/walkK.glb.
void WriteJob(const fs::path& dir, int n, const std::string& extra_task = {}) {
  fs::create_directories(dir / "in");
  std::string tasks;
  for (int k = 1; k <= n; ++k) {
    ASSERT_EQ(RunMocap("demo " + ShellQuote(dir / "in" / ("walk" + std::to_string(k) + ".bvh")) + " --seconds " +
                       std::to_string(k)).code, 0);
    tasks += std::string(tasks.empty() ? "" : ",") + R"({"command": "convert", "input": "in/walk)" + std::to_string(k) +
             R"(.bvh", "output": "out/walk)" + std::to_string(k) + R"(.glb"})";
  }
  if (!extra_task.empty()) tasks += "," + extra_task;
  std::ofstream(dir / "job.json") << R"({"tasks": [)" << tasks << "]}";
}

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(CliBatch, RunsEveryTaskLogsItAndFailuresStopNothing) {
  TempDirGuard dir("batch_run");
  WriteJob(dir.path, 4, R"({"command": "convert", "input": "in/missing.bvh", "output": "out/missing.glb"})");
  // Relative paths are the job file's: run from elsewhere.
  const CliRun run = RunMocap("batch " + ShellQuote(dir.path / "job.json") + " -j 2 --log " + ShellQuote(dir.path / "log.jsonl"));
  EXPECT_EQ(run.code, 4) << run.err;  // the worst task: an input that cannot be read
  for (int k = 1; k <= 4; ++k) {
    const fs::path out = dir.path / "out" / ("walk" + std::to_string(k) + ".glb");
    ASSERT_TRUE(fs::exists(out)) << out;
    EXPECT_EQ(RunMocap("validate " + ShellQuote(out)).code, 0);
    EXPECT_EQ(RunMocap("diff " + ShellQuote(dir.path / "in" / ("walk" + std::to_string(k) + ".bvh")) + " " + ShellQuote(out)).code, 0);
  }
  const std::vector<json> log = LogLines(dir.path / "log.jsonl");
  ASSERT_EQ(log.size(), 5u);
  std::set<int> tasks;
  for (const json& line : log) {
    const int k = line["task"].get<int>();
    tasks.insert(k);
    EXPECT_FALSE(line["skipped"].get<bool>());
    if (k < 4) {
      EXPECT_EQ(line["status"], 0);
      const std::string input = line["inputs"][0]["path"].get<std::string>();
      EXPECT_EQ(line["inputs"][0]["sha256"], Sha256Hex(ReadAll(dir.path / input))) << input;
      EXPECT_EQ(line["args"], json::array({"convert", input, line["outputs"][0]}));
    } else {
      EXPECT_EQ(line["status"], 4);
      ASSERT_FALSE(line["diagnostics"].empty());
      EXPECT_NE(line["diagnostics"][0].get<std::string>().find("in/missing.bvh"), std::string::npos);
    }
  }
  EXPECT_EQ(tasks, (std::set<int>{0, 1, 2, 3, 4}));
}

TEST(CliBatch, ResumesOnlyWhatIsMissingChangedOrFailed) {
  TempDirGuard dir("batch_resume");
  WriteJob(dir.path, 3);
  const std::string batch = "batch " + ShellQuote(dir.path / "job.json") + " --log " + ShellQuote(dir.path / "log.jsonl");
  ASSERT_EQ(RunMocap(batch).code, 0);
  const auto first_time = fs::last_write_time(dir.path / "out" / "walk1.glb");
  // One output removed, one input changed: those two run again, the third is skipped.
  fs::remove(dir.path / "out" / "walk2.glb");
  ASSERT_EQ(RunMocap("demo " + ShellQuote(dir.path / "in" / "walk3.bvh") + " --seconds 2 --fps 60").code, 0);
  const CliRun dry = RunMocap(batch + " --dry-run");
  EXPECT_EQ(dry.out, "skip 0: mocap convert in/walk1.bvh out/walk1.glb\nrun  1: mocap convert in/walk2.bvh out/walk2.glb\n"
                     "run  2: mocap convert in/walk3.bvh out/walk3.glb\n");
  ASSERT_EQ(RunMocap(batch).code, 0);
  EXPECT_EQ(fs::last_write_time(dir.path / "out" / "walk1.glb"), first_time);
  const std::vector<json> log = LogLines(dir.path / "log.jsonl");
  ASSERT_EQ(log.size(), 6u);
  int skipped = 0;
  for (size_t i = 3; i < 6; ++i) skipped += log[i]["skipped"].get<bool>() ? 1 : 0;
  EXPECT_EQ(skipped, 1);
  EXPECT_TRUE(fs::exists(dir.path / "out" / "walk2.glb"));
}

TEST(CliBatch, ShardsSplitTheTasksByIndex) {
  TempDirGuard dir("batch_shard");
  WriteJob(dir.path, 5);
  std::set<int> seen;
  for (int shard = 0; shard < 2; ++shard) {
    const fs::path log = dir.path / ("shard" + std::to_string(shard) + ".jsonl");
    ASSERT_EQ(RunMocap("batch " + ShellQuote(dir.path / "job.json") + " --shard " + std::to_string(shard) + "/2 --log " +
                       ShellQuote(log)).code, 0);
    for (const json& line : LogLines(log)) {
      const int k = line["task"].get<int>();
      EXPECT_EQ(k % 2, shard);
      EXPECT_TRUE(seen.insert(k).second) << "task " << k << " ran twice";
    }
  }
  EXPECT_EQ(seen, (std::set<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(RunMocap("batch " + ShellQuote(dir.path / "job.json") + " --shard 2/2").code, 2);
}

TEST(CliBatch, BadJobFilesAreLocated) {
  TempDirGuard dir("batch_bad");
  const auto Check = [&](const std::string& text, const std::string& where) {
    std::ofstream(dir.path / "job.json") << text;
    const CliRun run = RunMocap("batch " + ShellQuote(dir.path / "job.json"));
    EXPECT_EQ(run.code, 3) << text;
    EXPECT_NE(run.err.find(where), std::string::npos) << run.err;
    EXPECT_NE(run.err.find("GEN008"), std::string::npos) << run.err;
  };
  Check(R"({"tasks": {}})", "/tasks");
  Check(R"({"tasks": [{"command": "convert", "input": "a.bvh"}]})", "/tasks/0/output");
  Check(R"({"tasks": [{"args": ["convert", 3]}]})", "/tasks/0/args/1");
  Check(R"({"tasks": [)", "job.json:1:");
}

TEST(CliBatch, ConvertBatchExpandsItsPatternsAndPassesOptionsOn) {
  TempDirGuard dir("batch_convert");
  WriteJob(dir.path, 3);
  const CliRun run = RunMocap("convert --batch " + ShellQuote((dir.path / "in" / "walk*.bvh").string()) + " --out-dir " +
                              ShellQuote(dir.path / "out") + " --to bvh --rotation-order XYZ -j 2");
  ASSERT_EQ(run.code, 0) << run.err;
  for (int k = 1; k <= 3; ++k) {
    const std::string text = ReadAll(dir.path / "out" / ("walk" + std::to_string(k) + ".bvh"));
    EXPECT_NE(text.find("Zrotation Yrotation Xrotation"), std::string::npos);
    EXPECT_EQ(text.find("Yrotation Xrotation"), text.find("Zrotation Yrotation Xrotation") + 10);
  }
  EXPECT_EQ(RunMocap("convert --batch " + ShellQuote((dir.path / "none*.bvh").string()) + " --out-dir " +
                     ShellQuote(dir.path / "o")).code, 2);
  EXPECT_EQ(RunMocap("convert --batch " + ShellQuote((dir.path / "in" / "*.bvh").string())).code, 2);  // no --out-dir
}

// SIGTERM mid-batch: the running tasks stop and clean up, no output is partial; a restart
// converts only what is missing.
TEST(CliBatch, AKilledBatchLeavesNoPartialFileAndResumes) {
  TempDirGuard dir("batch_kill");
  WriteJob(dir.path, 12);
  const std::string cli = CliPath(), job = (dir.path / "job.json").string(), log = (dir.path / "log.jsonl").string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::execl(cli.c_str(), cli.c_str(), "batch", job.c_str(), "-j", "2", "--log", log.c_str(), nullptr);
    ::_exit(127);
  }
  // Stop it once the first output has appeared, while others are running or not started.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!fs::exists(dir.path / "out" / "walk1.glb") && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  const int code = WEXITSTATUS(status);
  EXPECT_TRUE(code == 128 + SIGTERM || code == 0) << code;  // 0: it had finished already
  size_t done = 0;
  for (const auto& entry : fs::directory_iterator(dir.path / "out")) {
    const std::string name = entry.path().filename().string();
    EXPECT_EQ(name.find(".mocap-tmp"), std::string::npos) << "temporary left: " << name;
    EXPECT_EQ(RunMocap("validate " + ShellQuote(entry.path())).code, 0) << name << " is not a complete file";
    ++done;
  }
  const CliRun again = RunMocap("batch " + ShellQuote(job) + " --log " + ShellQuote(log));
  ASSERT_EQ(again.code, 0) << again.err;
  size_t skipped = 0, resumed = 0;
  const std::vector<json> lines = LogLines(log);
  for (const json& line : lines) {
    if (line["skipped"].get<bool>()) ++skipped;
  }
  for (int k = 1; k <= 12; ++k) resumed += fs::exists(dir.path / "out" / ("walk" + std::to_string(k) + ".glb")) ? 1 : 0;
  EXPECT_EQ(resumed, 12u);
  // The restart skips the outputs the killed run finished and logged; a task stopped between its
  // output's rename and its exit (at most one per job slot) runs again.
  EXPECT_LE(skipped, done);
  EXPECT_GE(skipped + 2, done);
}

}  // namespace
}  // namespace mocap::test
