// SPDX-License-Identifier: MIT
// PC2 and MDD: byte-exact headers, streaming round trips, hostile input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "mocap/base/file_io.h"
#include "mocap/formats/vertex_cache.h"
#include "test_data.h"

namespace mocap::formats {
namespace {

std::vector<std::vector<float>> RandomFrames(size_t frames, uint32_t vertices, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-100.f, 100.f);
  std::vector<std::vector<float>> out(frames, std::vector<float>(3 * vertices));
  for (auto& f : out) {
    for (auto& x : f) x = u(rng);
  }
  out[0][0] = 1e-30f;  // denormal-range and extreme values must survive bit for bit
  out[0][1] = -3.4e38f;
  return out;
}

std::string Bytes(const std::filesystem::path& p) { return test::ReadText(p); }

// Writes a PC2 file of RandomFrames(frames, vertices, seed) and returns its bytes.
void WriteRandomPc2(const std::string& path, size_t frames, uint32_t vertices, uint32_t seed, std::string& bytes) {
  Diagnostics d;
  Pc2Writer w;
  ASSERT_TRUE(w.Open(path, vertices, 0.f, 1.f, d));
  for (const auto& f : RandomFrames(frames, vertices, seed)) ASSERT_TRUE(w.WriteFrame(f, d));
  ASSERT_TRUE(w.Close(d));
  bytes = Bytes(path);
}

TEST(Pc2Cache, WritesLittleEndianHeaderAndStreamsFrames) {
  const auto dir = test::TempDir("pc2");
  const std::string path = (dir / "a.pc2").string();
  const auto frames = RandomFrames(5, 7, 1);
  Diagnostics d;
  {
    Pc2Writer w;
    ASSERT_TRUE(w.Open(path, 7, 10.f, 1.f, d)) << d.FormatAll();
    for (const auto& f : frames) ASSERT_TRUE(w.WriteFrame(f, d));
    ASSERT_TRUE(w.Close(d));
  }
  const std::string b = Bytes(path);
  ASSERT_EQ(b.size(), 32u + 5 * 7 * 12);
  EXPECT_EQ(std::memcmp(b.data(), "POINTCACHE2\0", 12), 0);
  const unsigned char* u = reinterpret_cast<const unsigned char*>(b.data());
  EXPECT_EQ(u[12], 1);  // version 1, little-endian
  EXPECT_EQ(u[13] | u[14] | u[15], 0);
  EXPECT_EQ(u[16], 7);   // points
  EXPECT_EQ(u[28], 5);   // samples, patched on Close
  float start;
  std::memcpy(&start, b.data() + 20, 4);
  EXPECT_EQ(start, 10.f);

  CacheReadOptions o;
  o.fps = 24;
  auto r = ReadPc2(path, o);
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.value->vertex_count, 7u);
  ASSERT_EQ(r.value->frame_count(), 5u);
  for (size_t f = 0; f < 5; ++f) {
    const auto got = r.value->Frame(f);
    ASSERT_TRUE(std::equal(got.begin(), got.end(), frames[f].begin())) << "frame " << f;  // exact
  }
  EXPECT_DOUBLE_EQ(r.value->times_s[2], 12.0 / 24.0);
}

TEST(Pc2Cache, RejectsEveryTruncatedPrefixWithByteOffset) {
  const auto dir = test::TempDir("pc2t");
  std::string b;
  ASSERT_NO_FATAL_FAILURE(WriteRandomPc2((dir / "a.pc2").string(), 2, 3, 2, b));
  for (size_t n = 0; n < b.size(); ++n) {
    auto r = ParsePc2(std::string_view(b).substr(0, n), "t.pc2", {});
    ASSERT_FALSE(r.ok()) << "prefix " << n;
    ASSERT_FALSE(r.diagnostics.items().empty());
    const auto& item = r.diagnostics.items()[0];
    EXPECT_EQ(item.code, DiagCode::kCacheFormat);
    EXPECT_TRUE(item.where.has_byte_offset);
    if (n >= 12) {
      EXPECT_EQ(item.where.byte_offset, n) << "prefix " << n;  // points at the end of data
    }
  }
  auto trailing = ParsePc2(b + "xyz", "t.pc2", {});
  EXPECT_TRUE(trailing.ok());
  EXPECT_EQ(trailing.diagnostics.warning_count(), 1u);
}

TEST(Pc2Cache, SurvivesEveryPatchedByte) {
  const auto dir = test::TempDir("pc2p");
  std::string b;
  ASSERT_NO_FATAL_FAILURE(WriteRandomPc2((dir / "a.pc2").string(), 2, 2, 3, b));
  for (size_t i = 0; i < b.size(); ++i) {
    for (unsigned char v : {0x00, 0x7f, 0x80, 0xff}) {
      std::string m = b;
      m[i] = static_cast<char>(v);
      auto r = ParsePc2(m, "p.pc2", {});
      if (!r.ok()) {
        ASSERT_FALSE(r.diagnostics.items().empty());
        EXPECT_TRUE(r.diagnostics.items()[0].where.has_byte_offset);
      } else {
        EXPECT_EQ(r.value->positions.size(), 3u * r.value->vertex_count * r.value->times_s.size());
      }
    }
  }
  // A header announcing a huge cache: limit or truncation, never an allocation attempt.
  std::string huge = b;
  const int32_t big = 0x7fffffff;
  std::memcpy(huge.data() + 16, &big, 4);
  std::memcpy(huge.data() + 28, &big, 4);
  auto r = ParsePc2(huge, "h.pc2", {});
  ASSERT_FALSE(r.ok());
}

TEST(MddCache, WritesBigEndianWithFrameTimes) {
  const auto dir = test::TempDir("mdd");
  const std::string path = (dir / "a.mdd").string();
  const auto frames = RandomFrames(4, 5, 4);
  const std::vector<double> times = {0.0, 1.0 / 30, 2.0 / 30, 3.0 / 30};
  Diagnostics d;
  {
    MddWriter w;
    ASSERT_TRUE(w.Open(path, 5, times, d));
    for (const auto& f : frames) ASSERT_TRUE(w.WriteFrame(f, d));
    ASSERT_TRUE(w.Close(d)) << d.FormatAll();
  }
  const std::string b = Bytes(path);
  ASSERT_EQ(b.size(), 8u + 4 * 4 + 4 * 5 * 12);
  const unsigned char* u = reinterpret_cast<const unsigned char*>(b.data());
  EXPECT_EQ(u[3], 4);  // frames, big-endian
  EXPECT_EQ(u[0] | u[1] | u[2], 0);
  EXPECT_EQ(u[7], 5);  // points
  auto r = ReadMdd(path, {});
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  ASSERT_EQ(r.value->frame_count(), 4u);
  for (size_t f = 0; f < 4; ++f) {
    const auto got = r.value->Frame(f);
    ASSERT_TRUE(std::equal(got.begin(), got.end(), frames[f].begin())) << "frame " << f;
    EXPECT_EQ(r.value->times_s[f], static_cast<double>(static_cast<float>(times[f])));
  }
}

TEST(MddCache, CloseReportsMissingFrames) {
  const auto dir = test::TempDir("mddm");
  const std::vector<double> times = {0.0, 0.5};
  Diagnostics d;
  MddWriter w;
  ASSERT_TRUE(w.Open((dir / "m.mdd").string(), 1, times, d));
  const std::vector<float> one = {1, 2, 3};
  ASSERT_TRUE(w.WriteFrame(one, d));
  EXPECT_FALSE(w.Close(d));
  EXPECT_TRUE(d.HasErrors());
}

TEST(MddCache, RejectsEveryTruncatedPrefixAndPatchedByte) {
  const auto dir = test::TempDir("mddt");
  const std::string path = (dir / "a.mdd").string();
  const std::vector<double> times = {0.0, 0.1};
  Diagnostics d;
  {
    MddWriter w;
    ASSERT_TRUE(w.Open(path, 2, times, d));
    for (const auto& f : RandomFrames(2, 2, 5)) ASSERT_TRUE(w.WriteFrame(f, d));
    ASSERT_TRUE(w.Close(d));
  }
  const std::string b = Bytes(path);
  for (size_t n = 0; n < b.size(); ++n) {
    auto r = ParseMdd(std::string_view(b).substr(0, n), "t.mdd", {});
    ASSERT_FALSE(r.ok()) << "prefix " << n;
    EXPECT_TRUE(r.diagnostics.items()[0].where.has_byte_offset);
  }
  for (size_t i = 0; i < b.size(); ++i) {
    for (unsigned char v : {0x00, 0x7f, 0xff}) {
      std::string m = b;
      m[i] = static_cast<char>(v);
      auto r = ParseMdd(m, "p.mdd", {});
      if (!r.ok()) {
        EXPECT_TRUE(r.diagnostics.items()[0].where.has_byte_offset);
      }
    }
  }
}

TEST(Pc2Cache, WriterRejectsWrongFrameSizeAndNonFinite) {
  const auto dir = test::TempDir("pc2w");
  Diagnostics d;
  Pc2Writer w;
  ASSERT_TRUE(w.Open((dir / "w.pc2").string(), 2, 0.f, 1.f, d));
  const std::vector<float> short_frame = {1, 2, 3};
  EXPECT_FALSE(w.WriteFrame(short_frame, d));
  const std::vector<float> nan_frame = {1, 2, 3, 4, 5, std::nanf("")};
  EXPECT_FALSE(w.WriteFrame(nan_frame, d));
  EXPECT_TRUE(w.Close(d));
  EXPECT_EQ(w.frames_written(), 0u);
}

}  // namespace
}  // namespace mocap::formats
