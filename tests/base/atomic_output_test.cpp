// SPDX-License-Identifier: MIT
// The all-or-nothing output helper: temporaries beside the destination, renamed together on
// Commit, removed on failure, abort, destruction or SIGTERM; faults injected through the hook.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "mocap/base/atomic_output.h"
#include "mocap/base/atomic_output_testing.h"
#include "mocap/base/file_io.h"
#include "test_data.h"

namespace mocap {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> Names(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string Read(const fs::path& p) {
  Diagnostics d;
  return ReadFileBytes(p.string(), 1 << 20, d).value_or("<unreadable>");
}

void Put(const fs::path& p, const std::string& text) {
  Diagnostics d;
  ASSERT_TRUE(WriteFileBytes(p.string(), text, d)) << d.items()[0].message;
}

struct FaultReset {
  ~FaultReset() { testing::SetWriteFault(0, testing::WriteFault::kNone); }
};

TEST(AtomicOutput, NothingAppearsBeforeCommitAndEverythingTogetherAfter) {
  const fs::path dir = test::TempDir("atomic_commit");
  Put(dir / "a.gltf", "old a");
  OutputTransaction tx;
  Diagnostics d;
  OutputFile* bin = tx.Open((dir / "a.bin").string(), d);
  OutputFile* gltf = tx.Open((dir / "a.gltf").string(), d);
  ASSERT_TRUE(bin && gltf);
  ASSERT_TRUE(bin->Write("new bin", d) && gltf->Write("new a", d));
  EXPECT_EQ(Read(dir / "a.gltf"), "old a");
  EXPECT_FALSE(fs::exists(dir / "a.bin"));
  // The temporaries sit beside the outputs under the documented names.
  EXPECT_EQ(fs::path(bin->temp_path()).parent_path(), dir);
  EXPECT_EQ(fs::path(bin->temp_path()).filename().string().rfind(".a.bin.mocap-tmp." + std::to_string(::getpid()) + ".", 0), 0u);
  ASSERT_TRUE(tx.Commit(d));
  EXPECT_EQ(Names(dir), (std::vector<std::string>{"a.bin", "a.gltf"}));
  EXPECT_EQ(Read(dir / "a.bin"), "new bin");
  EXPECT_EQ(Read(dir / "a.gltf"), "new a");
  EXPECT_FALSE(d.HasErrors());
}

TEST(AtomicOutput, AbortAndDestructionLeaveTheOldFilesAndNoTemporaries) {
  const fs::path dir = test::TempDir("atomic_abort");
  Put(dir / "out.pc2", "previous");
  Diagnostics d;
  {
    OutputTransaction tx;
    OutputFile* f = tx.Open((dir / "out.pc2").string(), d);
    ASSERT_TRUE(f && f->Write("partial", d));
    EXPECT_EQ(Names(dir).size(), 2u);
    tx.Abort();
    EXPECT_EQ(Names(dir), std::vector<std::string>{"out.pc2"});
    ASSERT_TRUE(tx.Open((dir / "out.pc2").string(), d));
  }  // destroyed uncommitted
  EXPECT_EQ(Names(dir), std::vector<std::string>{"out.pc2"});
  EXPECT_EQ(Read(dir / "out.pc2"), "previous");
}

TEST(AtomicOutput, WriteFileBytesJoinsTheCurrentTransaction) {
  const fs::path dir = test::TempDir("atomic_join");
  OutputTransaction tx;
  Diagnostics d;
  {
    CurrentOutputScope scope(tx);
    ASSERT_TRUE(WriteFileBytes((dir / "x.asf").string(), "asf", d));
    ASSERT_TRUE(WriteFileBytes((dir / "x.amc").string(), "amc", d));
    EXPECT_FALSE(fs::exists(dir / "x.asf"));
    EXPECT_FALSE(fs::exists(dir / "x.amc"));
  }
  ASSERT_TRUE(tx.Commit(d));
  EXPECT_EQ(Read(dir / "x.asf"), "asf");
  EXPECT_EQ(Read(dir / "x.amc"), "amc");
  EXPECT_EQ(Names(dir).size(), 2u);
}

TEST(AtomicOutput, PatchesAHeaderWithoutMovingTheAppendPosition) {
  const fs::path dir = test::TempDir("atomic_patch");
  OutputTransaction tx;
  Diagnostics d;
  OutputFile* f = tx.Open((dir / "c.pc2").string(), d);
  ASSERT_TRUE(f && f->Write("0000", d) && f->Write("tail", d) && f->WriteAt(1, "99", d) && f->Write("!", d));
  EXPECT_FALSE(f->WriteAt(8, "xx", d));  // beyond the bytes written
  Diagnostics commit;
  EXPECT_FALSE(tx.Commit(commit));       // the failed patch poisons the set
  EXPECT_FALSE(fs::exists(dir / "c.pc2"));
  OutputFile* g = tx.Open((dir / "c.pc2").string(), d);
  ASSERT_TRUE(g && g->Write("0000tail", d) && g->WriteAt(1, "99", d) && g->Write("!", d));
  ASSERT_TRUE(tx.Commit(d));
  EXPECT_EQ(Read(dir / "c.pc2"), "0990tail!");
}

// Every failure names the path and the errno text, and leaves nothing behind.
void ExpectIoError(const Diagnostics& d, const fs::path& path, const std::string& errno_text) {
  ASSERT_TRUE(d.HasErrors());
  bool found = false;
  for (const Diagnostic& item : d.items()) {
    if (item.code == DiagCode::kIo && item.where.file == path.string() && item.message.find(errno_text) != std::string::npos) {
      found = true;
    }
  }
  EXPECT_TRUE(found) << "no GEN001 error at " << path << " saying '" << errno_text << "': " << d.items()[0].message;
}

TEST(AtomicOutput, InjectedFaultsFailWithTheErrnoTextAndLeaveNothing) {
  FaultReset reset;
  const fs::path dir = test::TempDir("atomic_faults");
  Put(dir / "keep.bvh", "old");
  const std::string big(100000, 'x');
  struct Case {
    testing::WriteFault fault;
    const char* text;
  };
  for (const Case& c : {Case{testing::WriteFault::kShort, std::strerror(ENOSPC)},
                        Case{testing::WriteFault::kEnospc, std::strerror(ENOSPC)},
                        Case{testing::WriteFault::kEio, std::strerror(EIO)}}) {
    testing::SetWriteFault(1, c.fault);
    Diagnostics d;
    EXPECT_FALSE(WriteFileBytes((dir / "keep.bvh").string(), big, d));
    ExpectIoError(d, dir / "keep.bvh", c.text);
    EXPECT_EQ(Names(dir), std::vector<std::string>{"keep.bvh"});
    EXPECT_EQ(Read(dir / "keep.bvh"), "old");
  }
  // A short write that the kernel follows with success is retried to the end.
  testing::SetWriteFault(1, testing::WriteFault::kShortResume);
  Diagnostics d;
  ASSERT_TRUE(WriteFileBytes((dir / "keep.bvh").string(), big, d));
  EXPECT_GE(testing::WriteCallCount(), 2u);
  EXPECT_EQ(Read(dir / "keep.bvh"), big);
}

TEST(AtomicOutput, DevFullReportsNoSpace) {
  if (!fs::exists("/dev/full")) GTEST_FAIL() << "/dev/full is missing on this machine";
  Diagnostics d;
  EXPECT_FALSE(WriteFileBytes("/dev/full", "bytes", d));
  ExpectIoError(d, "/dev/full", std::strerror(ENOSPC));
}

TEST(AtomicOutput, ReadOnlyFileIsNotReplaced) {
  const fs::path dir = test::TempDir("atomic_readonly");
  Put(dir / "ro.bvh", "protected");
  fs::permissions(dir / "ro.bvh", fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  Diagnostics d;
  EXPECT_FALSE(WriteFileBytes((dir / "ro.bvh").string(), "new", d));
  ExpectIoError(d, dir / "ro.bvh", std::strerror(EACCES));
  EXPECT_EQ(Names(dir), std::vector<std::string>{"ro.bvh"});
  EXPECT_EQ(Read(dir / "ro.bvh"), "protected");
}

TEST(AtomicOutput, VanishedDirectoryFailsTheCommit) {
  const fs::path dir = test::TempDir("atomic_vanish");
  OutputTransaction tx;
  Diagnostics d;
  OutputFile* f = tx.Open((dir / "sub_out.mdd").string(), d);
  ASSERT_TRUE(f && f->Write("data", d));
  fs::remove_all(dir);
  EXPECT_FALSE(tx.Commit(d));
  ExpectIoError(d, dir / "sub_out.mdd", std::strerror(ENOENT));
  EXPECT_FALSE(fs::exists(dir));
}

TEST(AtomicOutput, BudgetRefusesBeforeWriting) {
  const fs::path dir = test::TempDir("atomic_budget");
  OutputTransaction tx;
  tx.set_max_bytes(10);
  Diagnostics d;
  OutputFile* a = tx.Open((dir / "a").string(), d);
  ASSERT_TRUE(a && a->Write("123456", d));
  OutputFile* b = tx.Open((dir / "b").string(), d);
  ASSERT_TRUE(b);
  EXPECT_FALSE(b->Write("12345", d));
  ASSERT_TRUE(d.HasErrors());
  EXPECT_EQ(d.items().back().code, DiagCode::kLimitExceeded);
  EXPECT_EQ(b->bytes_written(), 0u);
  EXPECT_FALSE(tx.Commit(d));
  EXPECT_TRUE(Names(dir).empty());
}

TEST(AtomicOutput, SymlinkKeepsPointingAtTheNewFile) {
  const fs::path dir = test::TempDir("atomic_link");
  Put(dir / "real.bvh", "old");
  fs::create_symlink("real.bvh", dir / "link.bvh");
  Diagnostics d;
  ASSERT_TRUE(WriteFileBytes((dir / "link.bvh").string(), "new", d));
  EXPECT_TRUE(fs::is_symlink(dir / "link.bvh"));
  EXPECT_EQ(Read(dir / "real.bvh"), "new");
  EXPECT_EQ(Names(dir), (std::vector<std::string>{"link.bvh", "real.bvh"}));
}

TEST(AtomicOutput, SigtermRemovesTheTemporariesAndExits143) {
  const fs::path dir = test::TempDir("atomic_signal");
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    InstallOutputSignalHandlers();
    OutputTransaction tx;
    Diagnostics d;
    for (int i = 0; i < 300; ++i) {  // more than one block of registry slots
      OutputFile* f = tx.Open((dir / ("f" + std::to_string(i))).string(), d);
      if (!f || !f->Write("x", d) || !f->Finish(d)) ::_exit(1);
    }
    (void)!::write(ready[1], "r", 1);
    for (;;) ::pause();
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  EXPECT_EQ(Names(dir).size(), 300u);
  ::kill(child, SIGTERM);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 128 + SIGTERM);
  EXPECT_TRUE(Names(dir).empty());
  ::close(ready[0]);
  ::close(ready[1]);
}

// Fixture files written around the helper: its first write into a directory also recovers the
// directory (once per process), which these tests want to happen later.
void PutRaw(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

// A pid that no process has: a child that has exited and been reaped.
pid_t DeadPid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return child;
}

bool HasNote(const Diagnostics& d) {
  return std::any_of(d.items().begin(), d.items().end(), [](const Diagnostic& i) { return i.severity == Severity::kNote; });
}

TEST(AtomicOutput, AKillBetweenTheRenamesOfASetIsCompletedByTheNextWriter) {
  const fs::path dir = test::TempDir("atomic_journal");
  for (const char* name : {"a.gltf", "a.bin", "a.txt"}) PutRaw(dir / name, "old");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::setenv("MOCAP_TEST_COMMIT_CRASH", "1", 1);  // _exit(137) after the first rename
    OutputTransaction tx;
    Diagnostics d;
    for (const char* name : {"a.bin", "a.txt", "a.gltf"}) {
      OutputFile* f = tx.Open((dir / name).string(), d);
      if (!f || !f->Write(std::string("new ") + name, d)) ::_exit(1);
    }
    (void)tx.Commit(d);
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 137);
  // Half a set on disk: the first file is new, the others old, their temporaries and the journal wait.
  EXPECT_EQ(Read(dir / "a.bin"), "new a.bin");
  EXPECT_EQ(Read(dir / "a.txt"), "old");
  EXPECT_EQ(Read(dir / "a.gltf"), "old");
  const std::vector<std::string> left = Names(dir);
  EXPECT_EQ(std::count_if(left.begin(), left.end(), [](const std::string& n) { return n.rfind(".mocap-commit.", 0) == 0; }), 1);
  EXPECT_EQ(left.size(), 6u);  // 3 outputs, 2 temporaries, the journal
  // The next writer into the directory finishes the set before its own output.
  OutputTransaction next;
  Diagnostics d;
  OutputFile* f = next.Open((dir / "other.txt").string(), d);
  ASSERT_NE(f, nullptr);
  EXPECT_TRUE(HasNote(d)) << d.FormatAll();
  ASSERT_TRUE(f->Write("x", d) && next.Commit(d)) << d.FormatAll();
  EXPECT_EQ(Read(dir / "a.txt"), "new a.txt");
  EXPECT_EQ(Read(dir / "a.gltf"), "new a.gltf");
  EXPECT_EQ(Names(dir), (std::vector<std::string>{"a.bin", "a.gltf", "a.txt", "other.txt"}));
}

TEST(AtomicOutput, ATornJournalAndTemporariesOfDeadWritersAreRemovedNotMovedIntoPlace) {
  const fs::path dir = test::TempDir("atomic_torn");
  PutRaw(dir / "x.txt", "old");
  const std::string dead = std::to_string(DeadPid());
  const fs::path temp = dir / (".x.txt.mocap-tmp." + dead + ".1");
  const fs::path stray = dir / (".y.pc2.mocap-tmp." + dead + ".2");
  const fs::path alive = dir / (".z.pc2.mocap-tmp.1.3");  // pid 1 runs: its temporary stays
  PutRaw(temp, "new");
  PutRaw(stray, "partial");
  PutRaw(alive, "in progress");
  // Killed while writing its journal: the end marker is missing, so no rename had started.
  const std::string journal = std::string("mocap-commit-1") + '\0' + temp.string() + '\0' + (dir / "x.txt").string() + '\0';
  PutRaw(dir / (".mocap-commit." + dead + ".1"), journal);
  OutputTransaction next;
  Diagnostics d;
  ASSERT_NE(next.Open((dir / "w.txt").string(), d), nullptr);
  next.Abort();
  EXPECT_TRUE(HasNote(d)) << d.FormatAll();
  EXPECT_EQ(Read(dir / "x.txt"), "old");
  EXPECT_EQ(Names(dir), (std::vector<std::string>{".z.pc2.mocap-tmp.1.3", "x.txt"}));
}

TEST(AtomicOutput, FreeBytesOfTheDestinationFileSystem) {
  const auto free = FreeBytesFor((test::TempDir("atomic_free") / "x.pc2").string());
  ASSERT_TRUE(free.has_value());
  EXPECT_GT(*free, 0u);
}

}  // namespace
}  // namespace mocap
