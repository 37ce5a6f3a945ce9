// SPDX-License-Identifier: MIT
// Faults injected under every CLI writer: a full disk (/dev/full, and short writes through the
// helper's test hook MOCAP_TEST_WRITE_FAULT), a read-only file, a directory that vanishes
// mid-run, an output budget. Each gives its exit code with the path and the errno text and
// leaves nothing behind: no temporaries, the previous outputs byte-identical, .fbx included.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>
#include <thread>

#include "cli_run.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

// Every file of `dir` (name -> bytes).
std::map<std::string, std::string> Snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    // A link to a device (/dev/full) is named, not read: reading it never ends.
    files[e.path().filename().string()] = e.is_regular_file() ? ReadText(e.path()) : "<not a regular file>";
  }
  return files;
}

// A run with MOCAP_TEST_WRITE_FAULT set for the child only.
CliRun RunWithFault(const std::string& fault, const std::string& args) {
  const std::string err_file = (TempDir("faults_err") / "stderr").string();
  CliRun run;
  run.code = RunCommand("MOCAP_TEST_WRITE_FAULT=" + fault + " " + ShellQuote(CliPath()) + " " + args + " </dev/null 2>" +
                            ShellQuote(err_file),
                        &run.out);
  run.err = ReadText(err_file);
  return run;
}

struct Fixture {
  TempDirGuard dir{"output_faults"};
  fs::path walk = dir.path / "in" / "walk.bvh";
  fs::path out = dir.path / "out";
  Fixture() {
    fs::create_directories(walk.parent_path());
    fs::create_directories(out);
    EXPECT_EQ(RunMocap("demo " + ShellQuote(walk)).code, 0);
  }
};

void ExpectIoFailure(const CliRun& run, const fs::path& path, const std::string& errno_text) {
  EXPECT_EQ(run.code, 4) << run.err;
  EXPECT_NE(run.err.find(path.string()), std::string::npos) << "path missing: " << run.err;
  EXPECT_NE(run.err.find(errno_text), std::string::npos) << "errno text missing: " << run.err;
}

TEST(CliOutputFaults, ShortWritesInEveryConvertWriterLeaveThePreviousOutputs) {
  Fixture f;
  for (const std::string name : {"m.bvh", "m.glb", "m.gltf", "m.amc"}) {
    SCOPED_TRACE(name);
    const fs::path out = f.out / name;
    ASSERT_EQ(RunMocap("convert " + ShellQuote(f.walk) + " " + ShellQuote(out) + " --frames 0:9").code, 0);
    const auto before = Snapshot(f.out);
    // The first and the last write of the command: the first output, and the last of a set.
    for (const std::string fault : {"1:short", "2:short", "1:eio"}) {
      SCOPED_TRACE(fault);
      const CliRun run = RunWithFault(fault, "convert " + ShellQuote(f.walk) + " " + ShellQuote(out));
      // A .glb is written in pieces (header, JSON, binary chunk): its second write is faulted too.
      if (fault == "2:short" && name == "m.bvh") {
        EXPECT_EQ(run.code, 0) << "one output, written in one call: the second write never happens";
        ASSERT_EQ(RunMocap("convert " + ShellQuote(f.walk) + " " + ShellQuote(out) + " --frames 0:9").code, 0);
        continue;
      }
      ExpectIoFailure(run, f.out, fault == "1:eio" ? std::strerror(EIO) : std::strerror(ENOSPC));
      EXPECT_EQ(Snapshot(f.out), before);
    }
  }
}

TEST(CliOutputFaults, ShortWritesInEverySkinWriterLeaveNothing) {
  MOCAP_REQUIRE_SHARED();
  Fixture f;
  const std::string motion = (SharedData() / "bvh" / "makehuman" / "face-poseunits.bvh").string();
  const std::string mesh = (SharedData() / "body_models" / "makehuman").string();
  std::vector<std::string> names = {"s.pc2", "s.mdd", "s_##.obj"};
#ifdef MOCAP_HAVE_OPENEXR
  names.push_back("s.exr");  // a build without OpenEXR refuses .exr before writing anything
#endif
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    // The 3rd write: inside the stream of frames (PC2/MDD), the 3rd frame file (OBJ), the
    // sidecar after the textures Open EXR wrote (EXR).
    const std::string fault = std::string(name == "s.exr" ? "1" : "3") + ":short";
    const CliRun run = RunWithFault(fault, "skin " + ShellQuote(motion) + " --mesh " + ShellQuote(mesh) + " -o " +
                                               ShellQuote(f.out / name) + " --times 0,0.5,1,1.5,2");
    ExpectIoFailure(run, f.out, std::strerror(ENOSPC));
    EXPECT_TRUE(Snapshot(f.out).empty()) << Snapshot(f.out).begin()->first;
  }
}

TEST(CliOutputFaults, DevFullGivesNoSpaceAndTheReportToo) {
  Fixture f;
  const fs::path link = f.out / "full.bvh";
  fs::create_symlink("/dev/full", link);
  const CliRun run = RunMocap("convert " + ShellQuote(f.walk) + " " + ShellQuote(link));
  ExpectIoFailure(run, link, std::strerror(ENOSPC));
  const CliRun report = RunMocap("convert " + ShellQuote(f.walk) + " " + ShellQuote(f.out / "x.glb") + " --report /dev/full");
  ExpectIoFailure(report, "/dev/full", std::strerror(ENOSPC));
  EXPECT_EQ(Snapshot(f.out).size(), 1u);  // the link only: x.glb was not committed either
}

TEST(CliOutputFaults, ReadOnlyOutputIsRefusedAndKept) {
  Fixture f;
  const fs::path out = f.out / "ro.bvh";
  ASSERT_EQ(RunMocap("convert " + ShellQuote(f.walk) + " " + ShellQuote(out) + " --frames 0:3").code, 0);
  fs::permissions(out, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  const auto before = Snapshot(f.out);
  ExpectIoFailure(RunMocap("convert " + ShellQuote(f.walk) + " " + ShellQuote(out)), out, std::strerror(EACCES));
  EXPECT_EQ(Snapshot(f.out), before);
}

TEST(CliOutputFaults, DirectoryVanishingMidRunFailsTheCommit) {
  MOCAP_REQUIRE_SHARED();
  Fixture f;
  const fs::path dir = f.out / "vanishing";
  const std::string motion = (SharedData() / "bvh" / "makehuman" / "face-poseunits.bvh").string();
  const std::string mesh = (SharedData() / "body_models" / "makehuman").string();
  fs::create_directories(dir);
  const std::string err_file = (f.dir.path / "vanish.err").string();
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const std::string command = ShellQuote(CliPath()) + " skin " + ShellQuote(motion) + " --mesh " + ShellQuote(mesh) +
                                " -o " + ShellQuote(dir / "v.pc2") + " --fps 200 2>" + ShellQuote(err_file);
    ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait for the temporary (the run has started writing), then remove the directory.
  bool seen = false;
  for (int i = 0; i < 3000 && !seen; ++i) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) seen = seen || e.path().filename().string().find(".mocap-tmp.") != std::string::npos;
    if (!seen) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(seen) << "no temporary appeared";
  fs::remove_all(dir);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  const std::string err = ReadText(err_file);
  EXPECT_EQ(WEXITSTATUS(status), 4) << err;
  // The cache's commit or the rest mesh's temporary beside it fails, naming its path in `dir`.
  EXPECT_NE(err.find((dir / "v").string()), std::string::npos) << err;
  EXPECT_NE(err.find(std::strerror(ENOENT)), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir));
}

TEST(CliOutputFaults, OutputBudgetRefusesBeforeWriting) {
  MOCAP_REQUIRE_SHARED();
  Fixture f;
  const std::string motion = (SharedData() / "bvh" / "makehuman" / "face-poseunits.bvh").string();
  const std::string mesh = (SharedData() / "body_models" / "makehuman").string();
  const fs::path pc2 = f.out / "b.pc2";
  const std::string base = "skin " + ShellQuote(motion) + " --mesh " + ShellQuote(mesh) + " -o " + ShellQuote(pc2) + " --times 0,1";
  // With the rest mesh beside the cache, the estimate covers both files.
  const CliRun with_rest = RunMocap(base + " --max-output-bytes 5000000");
  ASSERT_EQ(with_rest.code, 0) << with_rest.err;
  const uint64_t both = fs::file_size(pc2) + fs::file_size(f.out / "b_rest.obj");
  EXPECT_GT(both, 1000000u);
  EXPECT_EQ(RunMocap(base + " --max-output-bytes " + std::to_string(both / 2)).code, 3);
  fs::remove(pc2);
  fs::remove(f.out / "b_rest.obj");
  // The cache alone has an exact size.
  const std::string skin = base + " --no-rest-mesh";
  const CliRun ok = RunMocap(skin);
  ASSERT_EQ(ok.code, 0) << ok.err;
  const uint64_t size = fs::file_size(pc2);
  const auto before = Snapshot(f.out);
  // The exact size passes; one byte less is refused with the computed size in the message.
  EXPECT_EQ(RunMocap(skin + " --max-output-bytes " + std::to_string(size)).code, 0);
  const CliRun refused = RunMocap(skin + " --max-output-bytes " + std::to_string(size - 1));
  EXPECT_EQ(refused.code, 3) << refused.err;
  EXPECT_NE(refused.err.find(std::to_string(size) + " bytes"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("--max-output-bytes"), std::string::npos) << refused.err;
  EXPECT_EQ(Snapshot(f.out), before);
  // convert: an estimate for the canonical writers, the exact size for BVH -> BVH.
  const CliRun glb = RunMocap("convert " + ShellQuote(f.walk) + " " + ShellQuote(f.out / "c.glb") + " --max-output-bytes 1000");
  EXPECT_EQ(glb.code, 3) << glb.err;
  const CliRun bvh = RunMocap("convert " + ShellQuote(f.walk) + " " + ShellQuote(f.out / "c.bvh") + " --max-output-bytes 1000");
  EXPECT_EQ(bvh.code, 3) << bvh.err;
  EXPECT_NE(bvh.err.find("--max-output-bytes"), std::string::npos) << bvh.err;
  EXPECT_EQ(Snapshot(f.out), before);
}

// .fbx is written by mocap's own writer (issue 20), all or nothing like every other output.
TEST(CliOutputFaults, FbxOutputIsAllOrNothing) {
  Fixture f;
  const fs::path out = f.out / "w.fbx";
  ASSERT_EQ(RunMocap("convert " + ShellQuote(f.walk) + " " + ShellQuote(out) + " --frames 0:9").code, 0);
  const auto before = Snapshot(f.out);
  for (const std::string fault : {"1:short", "1:eio", "1:enospc"}) {
    SCOPED_TRACE(fault);
    const CliRun run = RunWithFault(fault, "convert " + ShellQuote(f.walk) + " " + ShellQuote(out));
    EXPECT_EQ(run.code, 4) << run.err;
    EXPECT_NE(run.err.find(out.string()), std::string::npos) << run.err;
    EXPECT_EQ(Snapshot(f.out), before);
  }
  // demo and convert write it (any case of the extension); the refusal of issue 13 is gone.
  EXPECT_EQ(RunMocap("demo " + ShellQuote(f.out / "d.FBX")).code, 0);
  EXPECT_EQ(ReadText(f.out / "d.FBX").substr(0, 18), "Kaydara FBX Binary");
}

TEST(CliOutputFaults, StrictRefusalKeepsThePreviousOutput) {
  Fixture f;
  const fs::path out = f.out / "s.bvh";
  ASSERT_EQ(RunMocap("convert " + ShellQuote(f.walk) + " " + ShellQuote(out) + " --frames 0:3").code, 0);
  const auto before = Snapshot(f.out);
  // Downsampling is a loss: --strict refuses it (exit 1) and writes the report of the refusal.
  const fs::path report = f.dir.path / "report.json";
  const CliRun run = RunMocap("convert --strict " + ShellQuote(f.walk) + " " + ShellQuote(out) + " --fps 10 --report " +
                              ShellQuote(report));
  EXPECT_EQ(run.code, 1) << run.err;
  EXPECT_EQ(Snapshot(f.out), before);
  const auto json = ParseJson(ReadText(report));
  ASSERT_FALSE(json.is_discarded());
  EXPECT_EQ(json["exit_code"], 1);
}

}  // namespace
}  // namespace mocap::test

namespace mocap::test {
namespace {

// A set killed between its renames (MOCAP_TEST_COMMIT_CRASH=1: _exit(137) after the first, as a
// SIGKILL there would) is completed by the next command writing into the folder: the .gltf and
// the .bin it names end up from the same run.
TEST(CliOutputFaults, ASetKilledBetweenItsRenamesIsCompletedByTheNextCommand) {
  Fixture f;
  const fs::path gltf = f.out / "m.gltf";
  ASSERT_EQ(RunMocap("convert " + ShellQuote(f.walk) + " " + ShellQuote(gltf) + " --frames 0:9").code, 0);
  const auto old_set = Snapshot(f.out);
  CliRun killed;
  killed.code = RunCommand("MOCAP_TEST_COMMIT_CRASH=1 " + ShellQuote(CliPath()) + " convert " + ShellQuote(f.walk) + " " +
                               ShellQuote(gltf) + " </dev/null 2>/dev/null",
                           &killed.out);
  EXPECT_EQ(killed.code, 137) << killed.err;
  const auto half = Snapshot(f.out);
  EXPECT_NE(half.at("m.bin"), old_set.at("m.bin"));  // the .bin is renamed first, the .gltf not yet
  EXPECT_EQ(half.at("m.gltf"), old_set.at("m.gltf"));
  EXPECT_EQ(half.size(), 4u);  // m.gltf, m.bin, the .gltf's temporary, the journal
  const CliRun next = RunMocap("convert " + ShellQuote(f.walk) + " " + ShellQuote(f.out / "other.bvh"));
  EXPECT_EQ(next.code, 0) << next.err;
  EXPECT_NE(next.err.find("completed a set of outputs"), std::string::npos) << next.err;
  const auto whole = Snapshot(f.out);
  EXPECT_EQ(whole.size(), 3u);  // m.gltf, m.bin, other.bvh
  EXPECT_EQ(whole.at("m.bin"), half.at("m.bin"));
  EXPECT_NE(whole.at("m.gltf"), old_set.at("m.gltf"));
  // The completed pair is one run's: it reads back as the whole clip, not the 10 frames before.
  const CliRun info = RunMocap("info " + ShellQuote(gltf));
  EXPECT_EQ(info.code, 0) << info.err;
  EXPECT_EQ(RunMocap("diff " + ShellQuote(f.walk) + " " + ShellQuote(gltf)).code, 0);
}

}  // namespace
}  // namespace mocap::test
