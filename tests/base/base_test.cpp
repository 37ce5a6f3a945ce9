// SPDX-License-Identifier: MIT
// The base library: SHA-256 against the FIPS 180-4 examples, diagnostics merging and strictness,
// whole-file reads and writes.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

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

}  // namespace
}  // namespace mocap
