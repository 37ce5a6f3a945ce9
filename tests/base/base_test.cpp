// SPDX-License-Identifier: MIT
// The base library: SHA-256 against the FIPS 180-4 examples, diagnostics merging and strictness,
// whole-file reads and writes.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <sched.h>
#include <unistd.h>

#include "mocap/base/diagnostics.h"
#include "mocap/base/file_io.h"
#include "mocap/base/sha256.h"
#include "test_data.h"

namespace mocap {
namespace {

TEST(Sha256, MatchesFips180Examples) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// Sha256Hex takes the CPU's SHA extensions where it has them: it must agree with the portable
// rounds at every length around the block and padding boundaries, and on a long input.
TEST(Sha256, ExtensionsAgreeWithPortableRounds) {
  std::string bytes;
  uint32_t x = 12345;
  for (size_t n = 0; n <= 300; ++n) {
    EXPECT_EQ(Sha256Hex(bytes), Sha256HexPortable(bytes)) << n << " bytes";
    x = x * 1664525u + 1013904223u;
    bytes.push_back(static_cast<char>(x >> 24));
  }
  while (bytes.size() < (1u << 20) + 37) {
    x = x * 1664525u + 1013904223u;
    bytes.push_back(static_cast<char>(x >> 24));
  }
  EXPECT_EQ(Sha256Hex(bytes), Sha256HexPortable(bytes));
  EXPECT_EQ(Sha256HexPortable("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Diagnostics, MergesIdenticalWarningsAndCountsErrors) {
  Diagnostics d;
  d.Warning(DiagCode::kLossy, SourceLocation::File("a.bvh"), "dropped scale");
  d.Warning(DiagCode::kLossy, SourceLocation::File("a.bvh"), "dropped scale");
  ASSERT_EQ(d.items().size(), 1u);
  EXPECT_EQ(d.items()[0].count, 2u);
  EXPECT_FALSE(d.HasErrors());
  d.PromoteWarningsIfLossy();
  EXPECT_TRUE(d.HasErrors());
  EXPECT_EQ(CodeTag(DiagCode::kBvhChannelCount), "BVH005");
  EXPECT_EQ(CodeTag(DiagCode::kRetargetMapping), "RTG001");
  EXPECT_EQ(CodeTag(DiagCode::kMakeHumanSkeleton), "MH001");
  EXPECT_EQ(CodeTag(DiagCode::kBodyModelData), "BODY003");
}

TEST(Diagnostics, FormatsLikeACompiler) {
  Diagnostic d;
  d.code = DiagCode::kBvhChannelCount;
  d.where.file = "walk.bvh";
  d.where.line = 212;
  d.where.column = 17;
  d.message = "expected 69 channel values on frame 40, found 68";
  EXPECT_EQ(d.Format(), "walk.bvh:212:17: error[BVH005]: expected 69 channel values on frame 40, found 68");
}

TEST(FileIo, WritesReadsAndReportsLimitsAndMissingFiles) {
  const std::filesystem::path dir = test::TempDir("base_file_io");
  const std::string path = (dir / "bytes.bin").string();
  Diagnostics d;
  ASSERT_TRUE(WriteFileBytes(path, std::string("a\0b", 3), d));
  const auto bytes = ReadFileBytes(path, 100, d);
  ASSERT_TRUE(bytes);
  EXPECT_EQ(*bytes, std::string("a\0b", 3));
  EXPECT_FALSE(d.HasErrors());
  EXPECT_FALSE(ReadFileBytes(path, 2, d));
  ASSERT_TRUE(d.HasErrors());
  EXPECT_EQ(d.items().back().code, DiagCode::kLimitExceeded);
  Diagnostics missing;
  EXPECT_FALSE(ReadFileBytes((dir / "none").string(), 100, missing));
  EXPECT_EQ(missing.items()[0].code, DiagCode::kIo);
  EXPECT_EQ(missing.items()[0].where.file, (dir / "none").string());
  std::filesystem::remove_all(dir);
}

// ReadFileBuffer: the same bytes and the same diagnostics as ReadFileBytes, for a regular file,
// an empty one, one over the limit, a missing one, a directory and a device.
TEST(FileIo, FileBufferMatchesReadFileBytes) {
  const std::filesystem::path dir = test::TempDir("base_file_buffer");
  const std::string path = (dir / "bytes.bin").string(), empty = (dir / "empty.bin").string();
  std::string content;
  for (int i = 0; i < 200000; ++i) content += static_cast<char>((i * 7919) % 251);
  Diagnostics d;
  ASSERT_TRUE(WriteFileBytes(path, content, d));
  ASSERT_TRUE(WriteFileBytes(empty, "", d));
  const auto buffer = ReadFileBuffer(path, 1 << 20, d);
  ASSERT_TRUE(buffer);
  EXPECT_EQ(buffer->view(), content);
  EXPECT_EQ(buffer->bytes.get()[buffer->size], '\0');
  const auto none = ReadFileBuffer(empty, 100, d);
  ASSERT_TRUE(none);
  EXPECT_EQ(none->size, 0u);
  EXPECT_FALSE(d.HasErrors());
  for (const std::string& bad : {path, (dir / "none").string(), dir.string()}) {
    Diagnostics by_bytes, by_buffer;
    EXPECT_FALSE(ReadFileBytes(bad, 1000, by_bytes));
    EXPECT_FALSE(ReadFileBuffer(bad, 1000, by_buffer));
    EXPECT_EQ(by_buffer.FormatAll(), by_bytes.FormatAll()) << bad;
    EXPECT_TRUE(by_buffer.HasErrors()) << bad;
  }
  Diagnostics from_device;
  const auto device = ReadFileBuffer("/dev/null", 100, from_device);  // not a regular file
  ASSERT_TRUE(device);
  EXPECT_EQ(device->size, 0u);
  std::filesystem::remove_all(dir);
}

// Files from 4 MiB are read in parts on several threads: every size around the part boundaries
// (whole huge pages, a byte either side), on every core and on one (the affinity), reads the
// file's bytes exactly, the NUL after them, releasable or not.
TEST(FileIo, LargeFilesReadInPartsGiveTheFileExactly) {
  const std::filesystem::path dir = test::TempDir("base_parted_read");
  const std::string path = (dir / "large.bin").string();
  constexpr size_t kMiB = size_t{1} << 20;
  std::string content(17 * kMiB + 3, '\0');
  uint64_t state = 88172645463325252u;
  for (char& c : content) {
    state ^= state << 13, state ^= state >> 7, state ^= state << 17;
    c = static_cast<char>(state >> 56);
  }
  cpu_set_t saved;
  ASSERT_EQ(sched_getaffinity(0, sizeof saved, &saved), 0);
  for (const bool one_core : {false, true}) {
    if (one_core) {
      cpu_set_t one;
      CPU_ZERO(&one);
      for (int c = 0; c < CPU_SETSIZE; ++c) {
        if (CPU_ISSET(c, &saved)) {
          CPU_SET(c, &one);
          break;
        }
      }
      ASSERT_EQ(sched_setaffinity(0, sizeof one, &one), 0);
    }
    for (const size_t size : {4 * kMiB - 1, 4 * kMiB, 4 * kMiB + 1, 6 * kMiB + 7, 8 * kMiB + 1, 12 * kMiB + 5, 16 * kMiB, 17 * kMiB + 3}) {
      const std::string_view bytes(content.data(), size);
      Diagnostics d;
      ASSERT_TRUE(WriteFileBytes(path, bytes, d));
      const auto plain = ReadFileBuffer(path, uint64_t{1} << 30, d);
      const auto releasable = ReadReleasableFileBuffer(path, uint64_t{1} << 30, d);
      ASSERT_TRUE(plain && releasable) << d.FormatAll();
      EXPECT_TRUE(plain->view() == bytes) << size << (one_core ? " on one core" : "");
      EXPECT_TRUE(releasable->view() == bytes) << size << (one_core ? " on one core" : "");
      EXPECT_EQ(plain->bytes.get()[size], '\0') << size;
      EXPECT_EQ(releasable->bytes.get()[size], '\0') << size;
      EXPECT_EQ(releasable->source != nullptr, size >= kReleasableFileBytes) << size;
    }
  }
  ASSERT_EQ(sched_setaffinity(0, sizeof saved, &saved), 0);
  std::filesystem::remove_all(dir);
}

// FileBuffer::first_nul is the first NUL byte's offset (the size when there is none), found as
// the bytes are read: NULs at the start, the end, the edges of the scanned pieces and of the
// parts read on other threads, and two in different parts (the earlier one counts).
TEST(FileIo, TheFirstNulIsFoundAsTheBytesAreRead) {
  const std::filesystem::path dir = test::TempDir("base_first_nul");
  const std::string path = (dir / "nul.bin").string();
  constexpr size_t kMiB = size_t{1} << 20;
  constexpr size_t kKiB256 = size_t{256} << 10;  // a scanned piece
  std::string content(9 * kMiB + 5, 'x');
  uint64_t state = 88172645463325252u;
  for (char& c : content) {
    state ^= state << 13, state ^= state >> 7, state ^= state << 17;
    c = static_cast<char>((state >> 56) | 1);  // never 0
  }
  for (const size_t size : {size_t{1}, size_t{1000}, kKiB256 + 1, 4 * kMiB - 1, 4 * kMiB + 1, 9 * kMiB + 5}) {
    std::vector<std::vector<size_t>> placements = {{}, {0}, {size - 1}, {size / 2}};
    for (const size_t edge : {kKiB256 - 1, kKiB256, 2 * kMiB - 1, 2 * kMiB, 4 * kMiB - 1, 4 * kMiB, 6 * kMiB}) {
      if (edge < size) placements.push_back({edge});
    }
    if (size > 6 * kMiB) placements.push_back({6 * kMiB + 3, kMiB + 7});  // the later part's first
    for (const auto& nuls : placements) {
      std::string bytes = content.substr(0, size);
      for (const size_t at : nuls) bytes[at] = '\0';
      const size_t expected = std::min(bytes.find('\0'), size);
      Diagnostics d;
      ASSERT_TRUE(WriteFileBytes(path, bytes, d));
      const auto plain = ReadFileBuffer(path, uint64_t{1} << 30, d);
      const auto releasable = ReadReleasableFileBuffer(path, uint64_t{1} << 30, d);
      ASSERT_TRUE(plain && releasable) << d.FormatAll();
      ASSERT_TRUE(plain->view() == bytes);
      EXPECT_EQ(plain->first_nul, expected) << size;
      EXPECT_EQ(releasable->first_nul, expected) << size;
    }
  }
  std::filesystem::remove_all(dir);
}

// A releasable buffer gives pages back and reads them in again from its file; a small file, or
// none, is read as ReadFileBuffer reads it, not releasable.
TEST(FileIo, ReleasedBytesAreRestoredFromTheFile) {
  const std::filesystem::path dir = test::TempDir("base_file_release");
  const std::string path = (dir / "big.bin").string(), small = (dir / "small.bin").string();
  // 16 MiB at least: the ranges below reach past 14 MiB.
  std::string content(static_cast<size_t>(std::max<uint64_t>(kReleasableFileBytes, uint64_t{16} << 20)) + 12345, '\0');
  for (size_t i = 0; i < content.size(); ++i) content[i] = static_cast<char>('a' + (i * 7919) % 26);
  Diagnostics d;
  ASSERT_TRUE(WriteFileBytes(path, content, d));
  ASSERT_TRUE(WriteFileBytes(small, content.substr(0, 5000), d));
  const auto buffer = ReadReleasableFileBuffer(path, uint64_t{1} << 30, d);
  ASSERT_TRUE(buffer && buffer->source);
  EXPECT_EQ(buffer->view(), content);
  EXPECT_EQ(buffer->bytes.get()[buffer->size], '\0');
  // Whole pages inside the range only: the bytes around them are kept.
  buffer->Release(1000, size_t{3} << 20);
  buffer->Release(size_t{8} << 20, size_t{5} << 20);
  buffer->Release(content.size() - 100, 1000);  // within the last page: nothing
  EXPECT_EQ(buffer->view().substr(0, 4096), content.substr(0, 4096));
  EXPECT_EQ(buffer->view()[8192], '\0');  // given back: zeros until restored
  EXPECT_EQ(buffer->view().substr(content.size() - 100), content.substr(content.size() - 100));
  EXPECT_TRUE(buffer->Restore(0, 4096));  // nothing given back there
  EXPECT_EQ(buffer->view()[8192], '\0');
  EXPECT_TRUE(buffer->Restore(9 << 20, 1));  // only the part asked for comes back
  EXPECT_EQ(buffer->view()[9 << 20], content[9 << 20]);
  EXPECT_EQ(buffer->view()[(9 << 20) - 1], '\0');
  EXPECT_EQ(buffer->view()[(9 << 20) + 1], '\0');
  EXPECT_TRUE(buffer->Restore(size_t{8} << 20, size_t{5} << 20));  // the rest of the range, on both sides
  EXPECT_EQ(buffer->view().substr(size_t{8} << 20, size_t{5} << 20), content.substr(size_t{8} << 20, size_t{5} << 20));
  EXPECT_TRUE(buffer->Restore(0, content.size()));
  EXPECT_EQ(buffer->view(), content);
  // A file cut short meanwhile cannot give the bytes back.
  buffer->Release(size_t{10} << 20, size_t{4} << 20);
  std::filesystem::resize_file(path, size_t{11} << 20);
  EXPECT_FALSE(buffer->Restore(0, content.size()));
  const auto plain = ReadReleasableFileBuffer(small, uint64_t{1} << 30, d);
  ASSERT_TRUE(plain);
  EXPECT_FALSE(plain->source);
  EXPECT_EQ(plain->view(), content.substr(0, 5000));
  plain->Release(0, 5000);  // not releasable: nothing
  EXPECT_EQ(plain->view(), content.substr(0, 5000));
  EXPECT_TRUE(plain->Restore(0, 5000));
  EXPECT_FALSE(d.HasErrors());
  Diagnostics missing;
  EXPECT_FALSE(ReadReleasableFileBuffer((dir / "none").string(), 100, missing));
  EXPECT_TRUE(missing.HasErrors());
  std::filesystem::remove_all(dir);
}

// A lazy buffer reads its head at once and the rest as it is asked for (Restore), on several
// threads at once, a part at a time; CopyOut reads what is not in memory from the file; a file
// changed since cannot give its bytes; a small file is read whole, not releasable.
TEST(FileIo, LazyBuffersReadEachPartWhenAskedFor) {
  const std::filesystem::path dir = test::TempDir("base_lazy_read");
  const std::string path = (dir / "big.bin").string(), small = (dir / "small.bin").string();
  std::string content(size_t{13} << 20 | 777, '\0');
  for (size_t i = 0; i < content.size(); ++i) content[i] = static_cast<char>('a' + (i * 7919) % 26);
  Diagnostics d;
  ASSERT_TRUE(WriteFileBytes(path, content, d));
  ASSERT_TRUE(WriteFileBytes(small, content.substr(0, 5000), d));
  constexpr size_t kHead = size_t{2} << 20;
  {
    const auto buffer = ReadLazyFileBuffer(path, uint64_t{1} << 30, kHead, d);
    ASSERT_TRUE(buffer && buffer->source);
    EXPECT_EQ(buffer->size, content.size());
    EXPECT_EQ(buffer->loaded, kHead);
    EXPECT_EQ(buffer->first_nul, content.size());
    EXPECT_EQ(buffer->view().substr(0, kHead), content.substr(0, kHead));
    EXPECT_EQ(buffer->view()[kHead], '\0');  // not read yet
    EXPECT_EQ(buffer->view()[content.size() - 1], '\0');
    std::string copy(content.size() - kHead, '\0');  // from the file, the buffer left as it is
    EXPECT_TRUE(buffer->CopyOut(kHead, copy.size(), copy.data()));
    EXPECT_EQ(copy, content.substr(kHead));
    EXPECT_EQ(buffer->view()[kHead], '\0');
    // Two threads asking for interleaved parts of 300 001 bytes, the end's last.
    std::vector<std::thread> threads;
    std::atomic<bool> ok{true};
    for (size_t t = 0; t < 2; ++t) {
      threads.emplace_back([&, t] {
        for (size_t at = kHead + t * 300001; at < content.size(); at += 2 * 300001) {
          if (!buffer->Restore(at, 300001)) ok = false;
        }
      });
    }
    for (std::thread& t : threads) t.join();
    EXPECT_TRUE(ok);
    EXPECT_EQ(buffer->view(), content);
    EXPECT_EQ(buffer->bytes.get()[buffer->size], '\0');
  }
  {
    // Overlapping asks on four threads, and a copy out (a hash) while parts arrive: each waits
    // for bytes another is reading, none copies bytes not there yet.
    const auto buffer = ReadLazyFileBuffer(path, uint64_t{1} << 30, kHead, d);
    ASSERT_TRUE(buffer && buffer->source);
    std::vector<std::thread> threads;
    std::atomic<bool> ok{true};
    for (size_t t = 0; t < 4; ++t) {
      threads.emplace_back([&, t] {
        for (size_t at = kHead + t * 4099; at < content.size(); at += 700001) {
          if (!buffer->Restore(at, 1400001)) ok = false;
        }
      });
    }
    std::string copy(content.size(), '\0');
    threads.emplace_back([&] {
      if (!buffer->CopyOut(0, content.size(), copy.data())) ok = false;
    });
    for (std::thread& t : threads) t.join();
    EXPECT_TRUE(ok);
    EXPECT_TRUE(copy == content);
    EXPECT_TRUE(buffer->Restore(0, content.size()));
    EXPECT_TRUE(buffer->view() == content);
  }
  {
    const auto buffer = ReadLazyFileBuffer(path, uint64_t{1} << 30, kHead, d);
    ASSERT_TRUE(buffer && buffer->source);
    EXPECT_TRUE(buffer->Restore(size_t{5} << 20, 10));
    EXPECT_EQ(buffer->view().substr(size_t{5} << 20, 10), content.substr(size_t{5} << 20, 10));
    std::filesystem::resize_file(path, size_t{11} << 20);  // cut short: the rest cannot be had
    EXPECT_FALSE(buffer->Restore(size_t{6} << 20, 10));
    ASSERT_TRUE(WriteFileBytes(path, content, d));  // another file there now
    EXPECT_FALSE(buffer->Restore(size_t{7} << 20, 10));
  }
  {
    const auto whole = ReadLazyFileBuffer(path, uint64_t{1} << 30, content.size() + 1, d);  // a head past the end
    ASSERT_TRUE(whole);
    EXPECT_EQ(whole->loaded, content.size());
    EXPECT_EQ(whole->view(), content);
    const auto plain = ReadLazyFileBuffer(small, uint64_t{1} << 30, 100, d);
    ASSERT_TRUE(plain);
    EXPECT_FALSE(plain->source);
    EXPECT_EQ(plain->loaded, size_t{5000});
    EXPECT_EQ(plain->view(), content.substr(0, 5000));
  }
  EXPECT_FALSE(d.HasErrors()) << d.FormatAll();
  std::filesystem::remove_all(dir);
}

// CopyOut gives the bytes of any range, those given back read from the file without bringing
// their pages back, and refuses once the file has changed where it must be read; the buffer of
// a file of 2 MiB or more starts on a 2 MiB boundary (its huge pages are its own).
TEST(FileIo, CopyOutReadsGivenBackBytesFromTheFile) {
  const std::filesystem::path dir = test::TempDir("base_file_copy_out");
  const std::string path = (dir / "big.bin").string();
  // 8 MiB at least: the ranges below reach past 6 MiB.
  std::string content(static_cast<size_t>(std::max<uint64_t>(kReleasableFileBytes, uint64_t{8} << 20)) + 54321, '\0');
  for (size_t i = 0; i < content.size(); ++i) content[i] = static_cast<char>('a' + (i * 7919) % 26);
  Diagnostics d;
  ASSERT_TRUE(WriteFileBytes(path, content, d));
  const auto buffer = ReadReleasableFileBuffer(path, uint64_t{1} << 30, d);
  ASSERT_TRUE(buffer && buffer->source);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(buffer->bytes.get()) % (uintptr_t{2} << 20), 0u);
  const size_t page = static_cast<size_t>(::sysconf(_SC_PAGESIZE));
  buffer->Release(5000, size_t{1} << 20);
  buffer->Release(size_t{3} << 20, size_t{2} << 20);
  buffer->Release(size_t{4} << 20, size_t{2} << 20);  // overlapping the one before
  buffer->Release(size_t{3} << 20, size_t{2} << 20);  // and the same again
  std::string out(content.size(), '\0');
  const auto copies_match = [&](size_t offset, size_t length) {
    std::fill(out.begin(), out.end(), '\0');
    ASSERT_TRUE(buffer->CopyOut(offset, length, out.data())) << offset << "+" << length;
    EXPECT_EQ(out.substr(0, length), content.substr(offset, length)) << offset << "+" << length;
  };
  for (const auto& [offset, length] : std::vector<std::pair<size_t, size_t>>{{0, content.size()},
                                                                             {0, page},
                                                                             {page, 2 * page},
                                                                             {(size_t{1} << 20) - 3, 10000},
                                                                             {(size_t{3} << 20) + 1, 77},
                                                                             {(size_t{5} << 20) - 9, 20},
                                                                             {content.size() - 1, 1},
                                                                             {7, 0}}) {
    copies_match(offset, length);
  }
  EXPECT_EQ(buffer->view()[2 * page], '\0');  // still given back: not restored
  EXPECT_EQ(buffer->view()[(size_t{3} << 20) + 5], '\0');
  // Restored in part, then given back again, then all of it: still the file's bytes throughout.
  EXPECT_TRUE(buffer->Restore(size_t{3} << 20, 1));
  buffer->Release(size_t{3} << 20, size_t{1} << 20);
  copies_match(0, content.size());
  buffer->Release(page, content.size() - page);  // all but the first page
  copies_match(0, content.size());
  EXPECT_EQ(Sha256Hex(std::string_view(out.data(), content.size())), Sha256Hex(content));
  EXPECT_EQ(buffer->view()[page], '\0');
  EXPECT_FALSE(buffer->CopyOut(content.size() - 10, 11, out.data()));  // past the end
  // The file rewritten (same size, another time): the bytes in memory (the first page) still
  // copy; those that would come from the file do not.
  std::string changed = content;
  changed[8192] = '#';
  const auto written = std::filesystem::last_write_time(path);
  {
    std::FILE* f = std::fopen(path.c_str(), "r+b");
    ASSERT_NE(f, nullptr);
    std::fseek(f, 8192, SEEK_SET);
    std::fputc('#', f);
    std::fclose(f);
  }
  // Its time set apart from the one it was read at: file times are coarse, and a write within
  // the same tick would keep it.
  std::filesystem::last_write_time(path, written - std::chrono::hours(1));
  EXPECT_TRUE(buffer->CopyOut(0, page, out.data()));
  EXPECT_EQ(out.substr(0, page), content.substr(0, page));
  EXPECT_FALSE(buffer->CopyOut(0, 4 * page, out.data()));
  EXPECT_FALSE(buffer->Restore(0, 4 * page));  // nor is it read back into the buffer
  // Not releasable: a copy of the bytes.
  const auto plain = ReadFileBuffer(path, uint64_t{1} << 30, d);
  ASSERT_TRUE(plain && !plain->source);
  ASSERT_TRUE(plain->CopyOut(8000, 400, out.data()));
  EXPECT_EQ(out.substr(0, 400), changed.substr(8000, 400));
  EXPECT_EQ(out[8192 - 8000], '#');
  EXPECT_FALSE(d.HasErrors());
  std::filesystem::remove_all(dir);
}

// TextTrail tells the text read up to each 2 MiB boundary of the offsets (whole huge pages after
// the first part), once, in order, and the rest when the reader finishes.
TEST(FileIo, TextTrailTellsUpToEachHugePageBoundary) {
  constexpr size_t kMiB = size_t{1} << 20;
  std::vector<std::pair<size_t, size_t>> told;
  const std::function<void(size_t, size_t)> tell = [&](size_t b, size_t e) { told.emplace_back(b, e); };
  TextTrail trail(tell, 12345);
  for (size_t offset = 12345; offset < 9 * kMiB + 777; offset += 100000) trail.Advance(offset);
  trail.Advance(9 * kMiB + 777);
  ASSERT_EQ(told.size(), 4u);
  EXPECT_EQ(told[0], std::make_pair(size_t{12345}, 2 * kMiB));
  for (size_t i = 1; i < told.size(); ++i) EXPECT_EQ(told[i], std::make_pair(2 * i * kMiB, 2 * (i + 1) * kMiB));
  trail.Finish(9 * kMiB + 777);
  ASSERT_EQ(told.size(), 5u);
  EXPECT_EQ(told[4], std::make_pair(8 * kMiB, 9 * kMiB + 777));
  trail.Finish(9 * kMiB + 777);  // nothing more
  trail.Advance(9 * kMiB + 777);
  EXPECT_EQ(told.size(), 5u);
  // On a boundary exactly, and past several at once: one part, up to the last boundary passed.
  told.clear();
  TextTrail jumps(tell, 0);
  jumps.Advance(2 * kMiB);
  jumps.Advance(2 * kMiB);
  jumps.Advance(9 * kMiB);
  ASSERT_EQ(told.size(), 2u);
  EXPECT_EQ(told[0], std::make_pair(size_t{0}, 2 * kMiB));
  EXPECT_EQ(told[1], std::make_pair(2 * kMiB, 8 * kMiB));
  const std::function<void(size_t, size_t)> none;
  TextTrail quiet(none, 0);  // no one to tell: nothing happens
  quiet.Advance(5 * kMiB);
  quiet.Finish(6 * kMiB);
}

// The hash of bytes given in pieces of any size is the one of the whole.
TEST(Sha256, PiecesHashAsTheWhole) {
  std::string bytes(300000, '\0');
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>((i * 131) % 256);
  const std::string whole = Sha256Hex(bytes);
  for (size_t piece : {size_t{1}, size_t{7}, size_t{63}, size_t{64}, size_t{65}, size_t{4096}, size_t{100000}}) {
    Sha256 hash;
    for (size_t first = 0; first < bytes.size(); first += piece) hash.Update(std::string_view(bytes).substr(first, piece));
    EXPECT_EQ(hash.FinishHex(), whole) << piece;
  }
  Sha256 empty;
  empty.Update("");
  EXPECT_EQ(empty.FinishHex(), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

}  // namespace
}  // namespace mocap
