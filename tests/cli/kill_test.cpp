// SPDX-License-Identifier: MIT
// Kills `mocap convert` (.glb, .gltf + .bin, .bvh, .amc + .asf) and `mocap skin` (.pc2, .mdd,
// OBJ sequence, .exr + sidecar) with SIGKILL and SIGTERM at points spread over their run time
// and checks the destination: it holds the previous outputs byte for byte, or the complete new
// ones, or (when there were none) nothing; never a partial file or a mixed set. After SIGTERM
// no temporary remains; after SIGKILL the leftovers (".<name>.mocap-tmp.<pid>.<n>") never
// have a final name.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "cli_run.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;
using Files = std::map<std::string, std::string>;
using Clock = std::chrono::steady_clock;

bool IsTemporary(const std::string& name) { return name.find(".mocap-tmp.") != std::string::npos; }

// The final-named files of `dir`; temporaries are counted into `temporaries`.
Files FinalFiles(const fs::path& dir, int* temporaries = nullptr) {
  Files files;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (IsTemporary(name)) {
      if (temporaries) ++*temporaries;
      continue;
    }
    files[name] = ReadText(e.path());
  }
  return files;
}

void Restore(const fs::path& dir, const Files& files) {
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const auto& [name, bytes] : files) {
    std::FILE* f = std::fopen((dir / name).c_str(), "wb");
    ASSERT_TRUE(f);
    ASSERT_EQ(std::fwrite(bytes.data(), 1, bytes.size(), f), bytes.size());
    std::fclose(f);
  }
}

// Starts `mocap args...` with stdout and stderr to /dev/null; returns its pid.
pid_t Start(const std::vector<std::string>& args) {
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  const int null = ::open("/dev/null", O_WRONLY);
  ::dup2(null, 1);
  ::dup2(null, 2);
  std::vector<char*> argv;
  const std::string cli = CliPath();
  argv.push_back(const_cast<char*>(cli.c_str()));
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  ::execv(cli.c_str(), argv.data());
  ::_exit(127);
}

int Wait(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return status;
}

struct Case {
  std::string name;
  std::vector<std::string> old_args, new_args;  // write the previous outputs / the killed run
};

struct Tally {
  int kills = 0, partial_files = 0, mixed_sets = 0, temporaries_after_term = 0, temporaries_after_kill = 0;
  int old_state = 0, new_state = 0, empty_state = 0;
  int completed_by_next_writer = 0;  // SIGKILLs between the renames of a set (a journal left)
};

bool HasJournal(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().filename().string().rfind(".mocap-commit.", 0) == 0) return true;
  }
  return false;
}

// Outputs of one uninterrupted run of `args` into a fresh `dir`, and its duration.
Files Reference(const fs::path& dir, const std::vector<std::string>& args, double& seconds) {
  Restore(dir, {});
  const auto t0 = Clock::now();
  const int status = Wait(Start(args));
  seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << args[0] << " " << args.back();
  return FinalFiles(dir);
}

// Kill point k of n: SIGKILL or SIGTERM, with or without previous outputs.
void KillOnce(const Case& c, const fs::path& dir, const Files& old_files, const Files& new_files, double seconds, int k,
              int n, Tally& tally) {
  const bool term = k % 2 == 1;
  const bool with_old = (k / 2) % 2 == 0;
  Restore(dir, with_old ? old_files : Files{});
  const pid_t pid = Start(c.new_args);
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds * (k + 0.5) / n));
  ::kill(pid, term ? SIGTERM : SIGKILL);
  const int status = Wait(pid);
  if (term && WIFEXITED(status)) {
    EXPECT_TRUE(WEXITSTATUS(status) == 128 + SIGTERM || WEXITSTATUS(status) == 0) << WEXITSTATUS(status);
  }
  // A SIGKILL between the renames of a set leaves its journal: the next command writing into the
  // folder completes the set (here a one-frame conversion that is removed again).
  if (HasJournal(dir)) {
    ++tally.completed_by_next_writer;
    const fs::path probe = dir / "probe.bvh";
    EXPECT_EQ(Wait(Start({"convert", c.new_args[1], probe.string(), "--frames", "0:0"})), 0);
    fs::remove(probe);
    EXPECT_FALSE(HasJournal(dir));
  }
  int temporaries = 0;
  const Files now = FinalFiles(dir, &temporaries);
  (term ? tally.temporaries_after_term : tally.temporaries_after_kill) += temporaries;
  ++tally.kills;
  for (const auto& [name, bytes] : now) {
    const bool is_old = old_files.count(name) && with_old && old_files.at(name) == bytes;
    const bool is_new = new_files.count(name) && new_files.at(name) == bytes;
    if (!is_old && !is_new) {
      ++tally.partial_files;
      ADD_FAILURE() << c.name << " kill " << k << ": partial file " << name << " (" << bytes.size() << " bytes)";
    }
  }
  if (now == new_files) {
    ++tally.new_state;
  } else if (with_old && now == old_files) {
    ++tally.old_state;
  } else if (!with_old && now.empty()) {
    ++tally.empty_state;
  } else {
    ++tally.mixed_sets;
    ADD_FAILURE() << c.name << " kill " << k << (term ? " (SIGTERM)" : " (SIGKILL)") << ": neither the old, the new nor no set";
  }
}

TEST(CliKill, OutputsAreOldNewOrAbsentAtEveryKillPoint) {
  MOCAP_REQUIRE_SHARED();
  const TempDirGuard root("kill");
  const fs::path dir = root.path / "out";
  const std::string walk = (root.path / "walk.bvh").string();
  ASSERT_EQ(RunMocap("demo " + ShellQuote(walk) + " --fps 120 --seconds 40").code, 0);
  const std::string motion = (SharedData() / "bvh" / "makehuman" / "face-poseunits.bvh").string();
  const std::string mesh = (SharedData() / "body_models" / "makehuman").string();
  const auto out = [&](const std::string& name) { return (dir / name).string(); };
  const auto convert = [&](const std::string& name, const std::string& frames) {
    return std::vector<std::string>{"convert", walk, out(name), "--frames", frames};
  };
  const auto skin = [&](const std::string& name, const std::string& method, const std::string& fps) {
    return std::vector<std::string>{"skin", motion, "--mesh", mesh, "-o", out(name), "--method", method, "--fps", fps};
  };
  std::vector<Case> cases = {
      {"convert .glb", convert("w.glb", "0:99"), convert("w.glb", "0:")},
      {"convert .gltf", convert("w.gltf", "0:99"), convert("w.gltf", "0:")},
      {"convert .bvh", convert("w.bvh", "0:99"), convert("w.bvh", "0:")},
      {"convert .amc", convert("w.amc", "0:99"), convert("w.amc", "0:")},
      {"skin .pc2", skin("s.pc2", "rigid", "60"), skin("s.pc2", "lbs", "60")},
      {"skin .mdd", skin("s.mdd", "rigid", "60"), skin("s.mdd", "lbs", "60")},
      {"skin .obj", skin("s.obj", "rigid", "4"), skin("s.obj", "lbs", "4")},
  };
#ifdef MOCAP_HAVE_OPENEXR
  cases.push_back({"skin .exr", skin("s.exr", "rigid", "30"), skin("s.exr", "lbs", "30")});
#endif
  // 56 kill points in all: 7 per case with OpenEXR, 8 without.
  const int kPointsPerCase = static_cast<int>((56 + cases.size() - 1) / cases.size());
  Tally tally;
  const auto t0 = Clock::now();
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    double old_seconds = 0, seconds = 0;
    const Files old_files = Reference(dir, c.old_args, old_seconds);
    const Files new_files = Reference(dir, c.new_args, seconds);
    ASSERT_FALSE(new_files.empty());
    ASSERT_NE(old_files, new_files);
    std::cout << "[kill] " << c.name << ": run " << seconds << " s, " << new_files.size() << " file(s)\n";
    for (int k = 0; k < kPointsPerCase; ++k) KillOnce(c, dir, old_files, new_files, seconds, k, kPointsPerCase, tally);
  }
  std::cout << "[kill] " << tally.kills << " kill points in " << std::chrono::duration<double>(Clock::now() - t0).count()
            << " s: " << tally.partial_files << " partial files, " << tally.mixed_sets << " mixed sets; states old "
            << tally.old_state << ", new " << tally.new_state << ", empty " << tally.empty_state
            << "; temporaries left after SIGTERM " << tally.temporaries_after_term << ", after SIGKILL "
            << tally.temporaries_after_kill << "; sets completed by the next writer " << tally.completed_by_next_writer
            << "\n";
  EXPECT_GE(tally.kills, 50);
  EXPECT_EQ(tally.partial_files, 0);
  EXPECT_EQ(tally.mixed_sets, 0);
  EXPECT_EQ(tally.temporaries_after_term, 0);
  // Kills that land before the outputs are complete must have happened: a run that is always
  // over before the kill would test nothing.
  EXPECT_GT(tally.old_state + tally.empty_state, tally.kills / 4);
  // And some SIGKILLs landed while outputs were being written (their temporaries remain).
  EXPECT_GT(tally.temporaries_after_kill, 0);
}

}  // namespace
}  // namespace mocap::test
