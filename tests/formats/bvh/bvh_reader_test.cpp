// SPDX-License-Identifier: MIT
// BVH reader: the hostile cases of robustness.md 4.1 (one test each, exact code and location),
// conventions of the canonical conversion, frame rates and KeepFrames.
#include <gtest/gtest.h>
#include <pthread.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "mocap/formats/bvh.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "test_data.h"
#include "test_math.h"

namespace mocap::formats {
namespace {

// Line numbers of kBase (1-based) used in the expectations below.
constexpr const char* kBase =
    "HIERARCHY\n"                                                                   // 1
    "ROOT Hips\n"                                                                   // 2
    "{\n"                                                                           // 3
    "\tOFFSET 0 0 0\n"                                                              // 4
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"    // 5
    "\tJOINT Chest\n"                                                               // 6
    "\t{\n"                                                                         // 7
    "\t\tOFFSET 0 5 0\n"                                                            // 8
    "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"                                // 9
    "\t\tEnd Site\n"                                                                // 10
    "\t\t{\n"                                                                       // 11
    "\t\t\tOFFSET 0 3 0\n"                                                          // 12
    "\t\t}\n"                                                                       // 13
    "\t}\n"                                                                         // 14
    "}\n"                                                                           // 15
    "MOTION\n"                                                                      // 16
    "Frames: 2\n"                                                                   // 17
    "Frame Time: 0.0333333\n"                                                       // 18
    "0 1 2 3 4 5 6 7 8\n"                                                           // 19
    "1 2 3 4 5 6 7 8 9\n";                                                          // 20

std::string Base() { return kBase; }

// Replaces the first occurrence of `from` (which must exist).
std::string Patch(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

ParseResult<BvhDocument> Parse(const std::string& text, bool strict = false, Limits limits = {}) {
  BvhParseOptions options;
  options.strict = strict;
  options.limits = limits;
  return ParseBvh(text, "t.bvh", options);
}

// The first diagnostic with `code` and `severity` must have this location (column 0: any).
::testing::AssertionResult Has(const Diagnostics& d, Severity severity, DiagCode code, uint32_t line, uint32_t column = 0) {
  for (const Diagnostic& item : d.items()) {
    if (item.code != code || item.severity != severity) continue;
    if (item.where.line != line || (column && item.where.column != column)) {
      return ::testing::AssertionFailure() << "found " << item.Format() << "; expected line " << line << " col " << column
                                           << " severity " << static_cast<int>(severity);
    }
    if (item.where.file != "t.bvh") return ::testing::AssertionFailure() << "no file name in " << item.Format();
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "no " << CodeTag(code) << " in:\n" << d.FormatAll();
}

::testing::AssertionResult Fails(const ParseResult<BvhDocument>& r, DiagCode code, uint32_t line, uint32_t column = 0) {
  if (r.value) return ::testing::AssertionFailure() << "parsed although an error was expected";
  return Has(r.diagnostics, Severity::kError, code, line, column);
}

::testing::AssertionResult Warns(const ParseResult<BvhDocument>& r, DiagCode code, uint32_t line, uint32_t column = 0) {
  if (!r.value) return ::testing::AssertionFailure() << "failed:\n" << r.diagnostics.FormatAll();
  return Has(r.diagnostics, Severity::kWarning, code, line, column);
}

TEST(BvhReader, ParsesBaseDocument) {
  const auto r = Parse(Base());
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  const BvhDocument& d = *r.value;
  ASSERT_EQ(d.joints.size(), 2u);
  EXPECT_EQ(d.joints[1].name, "Chest");
  EXPECT_EQ(d.joints[1].parent, 0);
  EXPECT_EQ(d.joints[1].first_channel, 6u);
  EXPECT_EQ(d.joints[1].where.line, 6u);
  EXPECT_EQ(d.joints[1].end_sites.size(), 1u);
  EXPECT_EQ(d.joints[1].end_sites[0].where.line, 10u);
  EXPECT_EQ(d.channel_count, 9u);
  EXPECT_EQ(d.frame_count, 2);
  EXPECT_EQ(d.frame_time_text, "0.0333333");
  EXPECT_EQ(d.motion.back(), 9.0);
  EXPECT_TRUE(r.diagnostics.empty());
}

// 4.1 #1
TEST(BvhReader, HugeDeclaredFrameCountFailsOnLimit) {
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "Frames: 2", "Frames: 4294967295")), DiagCode::kLimitExceeded, 17, 9));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "Frames: 2", "Frames: 2147483648")), DiagCode::kLimitExceeded, 17, 9));
}

TEST(BvhReader, HugeDeclaredFrameCountNeverAllocatesBeyondInput) {
  Limits limits;
  limits.max_frames = UINT64_MAX;
  limits.max_values = UINT64_MAX;
  const auto r = Parse(Patch(Base(), "Frames: 2", "Frames: 4294967295"), false, limits);
  ASSERT_TRUE(Warns(r, DiagCode::kBvhFrameCountMismatch, 17, 9));
  EXPECT_EQ(r.value->frame_count, 2);
  EXPECT_EQ(r.value->declared_frames, 4294967295);
  EXPECT_LE(r.value->motion.capacity() * sizeof(double), Base().size() * 4);
}

// 4.1 #2
TEST(BvhReader, FrameCountUsesStrictIntegerParser) {
  for (const char* bad : {"-1", "3.5", "1e30", "nan", "0x10", "+5", "2a"}) {
    EXPECT_TRUE(Fails(Parse(Patch(Base(), "Frames: 2", std::string("Frames: ") + bad)), DiagCode::kBvhBadInteger, 17, 9)) << bad;
  }
  const auto r = Parse(Patch(Base(), "Frames: 2", "Frames: 002"));
  EXPECT_TRUE(Warns(r, DiagCode::kBvhBadInteger, 17, 9));
  EXPECT_EQ(r.value->frame_count, 2);
  EXPECT_TRUE(Parse(Patch(Base(), "Frames: 2", "Frames: 007")).value.has_value());
}

// 4.1 #3
TEST(BvhReader, ZeroFramesWithoutMotionLines) {
  std::string text = Base();
  text = text.substr(0, text.find("0 1 2 3"));
  const auto r = Parse(Patch(text, "Frames: 2", "Frames: 0"));
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.value->frame_count, 0);
  const auto m = ToCanonical(*r.value);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m.value->clip.frame_count, 0);
  EXPECT_EQ(m.value->clip.duration_s(), 0.0);
  EXPECT_EQ(Parse(WriteBvh(*r.value)).value->frame_count, 0);
}

// 4.1 #4
TEST(BvhReader, MoreRowsThanFramesKeepsAllRowsWithWarning) {
  const auto r = Parse(Patch(Base(), "Frames: 2", "Frames: 1"));
  ASSERT_TRUE(Warns(r, DiagCode::kBvhFrameCountMismatch, 17, 9));
  EXPECT_EQ(r.value->frame_count, 2);
  EXPECT_EQ(r.value->declared_frames, 1);
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "Frames: 2", "Frames: 1"), true), DiagCode::kBvhFrameCountMismatch, 17, 9));
}

TEST(BvhReader, FewerRowsThanFramesKeepsRowsWithWarning) {
  const auto r = Parse(Patch(Base(), "Frames: 2", "Frames: 5"));
  ASSERT_TRUE(Warns(r, DiagCode::kBvhFrameCountMismatch, 17, 9));
  EXPECT_EQ(r.value->frame_count, 2);
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "Frames: 2", "Frames: 5"), true), DiagCode::kBvhFrameCountMismatch, 17));
}

// 4.1 #5
TEST(BvhReader, LastRowCutOffIsDroppedWithWarning) {
  std::string text = Base();
  text.resize(text.size() - 6);  // "1 2 3 4 5 6" + cut
  const auto r = Parse(text);
  ASSERT_TRUE(Warns(r, DiagCode::kBvhChannelCount, 20, 1));
  EXPECT_TRUE(Has(r.diagnostics, Severity::kWarning, DiagCode::kBvhFrameCountMismatch, 17));
  EXPECT_EQ(r.value->frame_count, 1);
  // Cut inside a number ("1e" of "1e5").
  const auto cut = Parse(Patch(Base(), "1 2 3 4 5 6 7 8 9\n", "1 2 3 4 5 6 7 8 1e"));
  ASSERT_TRUE(Warns(cut, DiagCode::kBvhChannelCount, 20, 1));
  EXPECT_EQ(cut.value->frame_count, 1);
}

TEST(BvhReader, MissingFinalNewlineIsFine) {
  std::string text = Base();
  text.pop_back();
  const auto r = Parse(text);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r.diagnostics.empty()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.value->frame_count, 2);
}

// 4.1 #6
TEST(BvhReader, RowWithTooFewValuesIsLocatedError) {
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "0 1 2 3 4 5 6 7 8\n", "0 1 2 3 4 5 6 7\n")), DiagCode::kBvhChannelCount, 19, 16));
}

TEST(BvhReader, RowWithTooManyValuesIsLocatedError) {
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "0 1 2 3 4 5 6 7 8\n", "0 1 2 3 4 5 6 7 8 9\n")), DiagCode::kBvhChannelCount, 19, 19));
}

// 4.1 #7 and #8
TEST(BvhReader, BadFrameTimesAreRejected) {
  for (const char* bad : {"0", "-0.0333", "1e-40", "inf", "nan", "1e-9", "abc"}) {
    EXPECT_TRUE(Fails(Parse(Patch(Base(), "Frame Time: 0.0333333", std::string("Frame Time: ") + bad)), DiagCode::kBvhBadFrameTime, 18, 13))
        << bad;
  }
}

// 4.1 #9
TEST(BvhReader, BadChannelCounts) {
  const std::string from = "CHANNELS 6 Xposition";
  EXPECT_TRUE(Fails(Parse(Patch(Base(), from, "CHANNELS 4294967295 Xposition")), DiagCode::kBvhBadChannelCount, 5, 11));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), from, "CHANNELS -3 Xposition")), DiagCode::kBvhBadInteger, 5, 11));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), from, "CHANNELS 7 Xposition")), DiagCode::kBvhBadChannelCount, 5, 11));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), from, "CHANNELS 2.5 Xposition")), DiagCode::kBvhBadInteger, 5, 11));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), from, "CHANNELS Xposition")), DiagCode::kBvhBadInteger, 5, 11));
  // Declared 6 but 7 names, or 3 names before the next keyword.
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 2 Zrotation Xrotation Yrotation")),
                    DiagCode::kBvhBadChannelCount, 9, 34));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 4 Zrotation Xrotation Yrotation")),
                    DiagCode::kBvhBadChannelCount, 9, 12));
}

// 4.1 #10
TEST(BvhReader, UnknownAndDuplicateChannels) {
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "3 Zrotation Xrotation Yrotation", "3 Zrotation Wrotation Yrotation")), DiagCode::kBvhBadChannel, 9, 24));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "3 Zrotation Xrotation Yrotation", "3 Zrotation Xscale Yrotation")), DiagCode::kBvhBadChannel, 9, 24));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "3 Zrotation Xrotation Yrotation", "3 Xrotation Xrotation Yrotation")), DiagCode::kBvhBadChannel, 9, 24));
  const auto lower = Parse(Patch(Base(), "3 Zrotation Xrotation Yrotation", "3 zrotation xROTATION yrotation"));
  ASSERT_TRUE(lower.ok());
  EXPECT_EQ(lower.value->joints[1].channels[1], BvhChannel::kXrotation);
  // Positions only, no rotations: identity rotation, translation from the channels.
  const auto positions = Parse(Patch(Base(), "3 Zrotation Xrotation Yrotation", "3 Xposition Yposition Zposition"));
  ASSERT_TRUE(positions.ok());
  const auto m = ToCanonical(*positions.value);
  ASSERT_TRUE(m.ok());
  EXPECT_TRUE(test::QuatNear(m.value->clip.rotations[1], QuatIdentity(), 0));
  EXPECT_EQ(m.value->clip.translation(0, 1), Vec3(6, 7, 8));
}

// 4.1 #11
TEST(BvhReader, ChannelsInTheWrongPlace) {
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "\t\tEnd Site", "\t\tCHANNELS 1 Xrotation\n\t\tEnd Site")), DiagCode::kBvhDuplicateSection, 10, 3));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "\t}\n}\nMOTION", "\t}\n\tCHANNELS 1 Xrotation\n}\nMOTION")), DiagCode::kBvhDuplicateSection, 15, 2));
  // CHANNELS after a child JOINT block, and after an End Site block (the joint had none before).
  const std::string root_channels = "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n";
  EXPECT_TRUE(Fails(Parse(Patch(Patch(Base(), root_channels, ""), "\t}\n}\nMOTION", "\t}\n\tCHANNELS 1 Xrotation\n}\nMOTION")),
                    DiagCode::kBvhUnexpectedToken, 14, 2));
  EXPECT_TRUE(Fails(Parse(Patch(Patch(Base(), "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n", ""), "\t\t}\n\t}", "\t\t}\n\t\tCHANNELS 1 Xrotation\n\t}")),
                    DiagCode::kBvhUnexpectedToken, 13, 3));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "\t\t\tOFFSET 0 3 0", "\t\t\tOFFSET 0 3 0 CHANNELS 1 Xrotation")), DiagCode::kBvhUnexpectedToken, 12, 17));
}

// 4.1 #12
TEST(BvhReader, EndSiteVariants) {
  const auto missing = Parse(Patch(Base(), "\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 3 0\n\t\t}\n", ""));
  ASSERT_TRUE(missing.ok());
  EXPECT_TRUE(Has(missing.diagnostics, Severity::kNote, DiagCode::kBvhMissingEndSite, 6, 2));
  EXPECT_TRUE(missing.value->joints[1].end_sites.empty());
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "End Site", "End\n")), DiagCode::kBvhUnexpectedToken, 12, 3));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "\t\t\tOFFSET 0 3 0", "\t\t\tOFFSET 0 3 0\n\t\t\tJOINT X\n")), DiagCode::kBvhUnexpectedToken, 13, 4));
  EXPECT_TRUE(Fails(Parse("HIERARCHY\nEnd Site\n{\n\tOFFSET 0 0 0\n}\nMOTION\nFrames: 0\nFrame Time: 1\n"), DiagCode::kBvhUnexpectedToken, 2, 1));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "\t\t\tOFFSET 0 3 0\n", "")), DiagCode::kBvhMissingOffset, 12, 3));
}

std::string Nested(int depth) {
  std::string text = "HIERARCHY\nROOT J0\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n";
  for (int i = 1; i < depth; ++i) text += "JOINT J" + std::to_string(i) + "\n{\nOFFSET 0 1 0\n";
  for (int i = 0; i < depth; ++i) text += "}\n";
  return text + "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n";
}

void* ParseNestedOnSmallStack(void* out) {
  *static_cast<ParseResult<BvhDocument>*>(out) = Parse(Nested(100000));
  return nullptr;
}

// 4.1 #13
TEST(BvhReader, DeepNestingHitsDepthLimitOnSmallStack) {
  ParseResult<BvhDocument> result;
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setstacksize(&attr, 256 * 1024);
  pthread_t thread;
  ASSERT_EQ(pthread_create(&thread, &attr, &ParseNestedOnSmallStack, &result), 0);
  pthread_join(thread, nullptr);
  pthread_attr_destroy(&attr);
  // J256 is the 257th joint: line 6 + 3 * 255.
  EXPECT_TRUE(Fails(result, DiagCode::kBvhDepthLimit, 6 + 3 * 255, 1));
  EXPECT_TRUE(Parse(Nested(200)).ok());
}

TEST(BvhReader, MillionSiblingJointsHitJointLimit) {
  std::string text = "HIERARCHY\nROOT R\n{\nOFFSET 0 0 0\n";
  text.reserve(30'000'000);
  for (int i = 0; i < 1'000'000; ++i) text += "JOINT S" + std::to_string(i) + " { OFFSET 0 0 0 }\n";
  text += "}\nMOTION\nFrames: 0\nFrame Time: 0.1\n";
  EXPECT_TRUE(Fails(Parse(text), DiagCode::kLimitExceeded, 5 + 9999, 1));  // joint 10001
}

// 4.1 #14
TEST(BvhReader, ValueCountOverflowIsLimitNotWrap) {
  std::string text = "HIERARCHY\nROOT R\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n";
  for (int i = 0; i < 9999; ++i) text += "JOINT S" + std::to_string(i) + " { OFFSET 0 0 0 CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation }\n";
  const size_t motion_line = 6 + 9999 + 2;
  text += "}\nMOTION\nFrames: 70000\nFrame Time: 0.1\n";
  EXPECT_TRUE(Fails(Parse(text), DiagCode::kLimitExceeded, static_cast<uint32_t>(motion_line), 9));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "Frames: 2", "Frames: 18446744073709551616")), DiagCode::kLimitExceeded, 17, 9));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "Frames: 2", "Frames: 99999999999999999999999999")), DiagCode::kLimitExceeded, 17, 9));
}

// 4.1 #15
TEST(BvhReader, UnbalancedBraces) {
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "\t}\n}\nMOTION", "\t}\nMOTION")), DiagCode::kBvhUnexpectedToken, 15, 1));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "\t}\n}\nMOTION", "\t}\n}\n}\nMOTION")), DiagCode::kBvhUnexpectedToken, 16, 1));
  const auto attached = Parse(Patch(Base(), "ROOT Hips\n{", "ROOT Hips{"));
  ASSERT_TRUE(Warns(attached, DiagCode::kBvhUnexpectedToken, 2, 10));
  EXPECT_EQ(attached.value->joints[0].name, "Hips");
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "\tOFFSET 0 0 0", "\tOFFSET0 0 0")), DiagCode::kBvhUnexpectedToken, 4, 2));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "ROOT Hips\n{", "ROOT Hips\n{\n{")), DiagCode::kBvhUnexpectedToken, 4, 1));
}

// 4.1 #16
TEST(BvhReader, OffsetVariants) {
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "\tOFFSET 0 0 0\n", "")), DiagCode::kBvhMissingOffset, 5, 2));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "\tOFFSET 0 0 0", "\tOFFSET 0 0")), DiagCode::kBvhBadNumber, 5, 2));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "\tOFFSET 0 0 0", "\tOFFSET 0 0 0 0")), DiagCode::kBvhUnexpectedToken, 4, 15));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "\tOFFSET 0 0 0", "\tOFFSET 0 0 0\n\tOFFSET 0 0 0")), DiagCode::kBvhDuplicateSection, 5, 2));
  const auto after = Parse(Patch(Base(), "\t\tOFFSET 0 5 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation",
                                 "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n\t\tOFFSET 0 5 0"));
  ASSERT_TRUE(Warns(after, DiagCode::kBvhUnexpectedToken, 9, 3));
  EXPECT_EQ(after.value->joints[1].offset[1], 5.0);
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "\tOFFSET 0 0 0", "\tOFFSET 0 nan 0")), DiagCode::kBvhNonFinite, 4, 11));
}

// 4.1 #17
TEST(BvhReader, JointNameProblems) {
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "JOINT Chest", "JOINT Hips")), DiagCode::kBvhDuplicateName, 6, 8));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "JOINT Chest", "JOINT")), DiagCode::kBvhEmptyName, 6, 7));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "ROOT Hips\n{", "ROOT {")), DiagCode::kBvhEmptyName, 2, 5));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "JOINT Chest", "JOINT " + std::string(1 << 20, 'n'))), DiagCode::kLimitExceeded, 6, 8));
  const auto spaced = Parse(Patch(Base(), "JOINT Chest", "JOINT Upper  Chest"));
  ASSERT_TRUE(Warns(spaced, DiagCode::kBvhSuspiciousName, 6, 8));
  EXPECT_EQ(spaced.value->joints[1].name, "Upper Chest");
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "JOINT Chest", std::string("JOINT Ch\0est", 12))), DiagCode::kBvhBadEncoding, 6, 10));
  const auto utf8 = Parse(Patch(Base(), "JOINT Chest", "JOINT Ch\xC3\xA9st"));
  ASSERT_TRUE(utf8.ok());
  EXPECT_TRUE(utf8.diagnostics.empty());
  EXPECT_TRUE(Warns(Parse(Patch(Base(), "JOINT Chest", "JOINT Ch\xFF\xFEst")), DiagCode::kBvhSuspiciousName, 6, 8));
}

// 4.1 #18
TEST(BvhReader, RootVariants) {
  EXPECT_TRUE(Fails(Parse("HIERARCHY\nMOTION\nFrames: 0\nFrame Time: 0.1\n"), DiagCode::kBvhNoRoot, 2, 1));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "JOINT Chest", "ROOT Chest")), DiagCode::kBvhUnexpectedToken, 6, 2));
  const auto two = ParseBvh(test::ReadText(test::OwnData() / "bvh" / "several_roots.bvh"), "t.bvh", {});
  ASSERT_TRUE(two.ok());
  EXPECT_EQ(two.value->joints[2].parent, -1);
  EXPECT_TRUE(two.value->joints[2].is_root_keyword);
}

// 4.1 #19
TEST(BvhReader, EncodingsAndWhitespace) {
  std::string crlf;
  for (char c : Base()) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  std::string cr = Base();
  std::replace(cr.begin(), cr.end(), '\n', '\r');
  const std::string expected = WriteBvh(*Parse(Base()).value);
  for (const std::string& variant : {crlf, cr, Patch(Patch(Base(), "OFFSET 0 0 0", "OFFSET\f0\v0\t0"), "Frames: 2", "Frames:\t2")}) {
    const auto r = Parse(variant);
    ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
    EXPECT_EQ(WriteBvh(*r.value), expected);
  }
  EXPECT_TRUE(Fails(Parse(Patch(crlf, "0 1 2 3 4 5 6 7 8", "0 1 2 3 4 5 6 7 x")), DiagCode::kBvhBadNumber, 19, 17));
  EXPECT_TRUE(Fails(Parse(Patch(cr, "0 1 2 3 4 5 6 7 8", "0 1 2 3 4 5 6 7 x")), DiagCode::kBvhBadNumber, 19, 17));
  const auto bom = Parse("\xEF\xBB\xBF" + Base());
  ASSERT_TRUE(Warns(bom, DiagCode::kBvhBadEncoding, 1, 1));
  EXPECT_TRUE(Fails(Parse(std::string("\xFF\xFEH\0I\0", 6)), DiagCode::kBvhBadEncoding, 1, 1));
  const auto padded = Parse(Base() + std::string(64, '\0'));
  ASSERT_TRUE(Warns(padded, DiagCode::kBvhBadEncoding, 21, 1));
  EXPECT_EQ(padded.value->frame_count, 2);
}

// 4.1 #20
TEST(BvhReader, KeywordVariants) {
  const std::string expected = WriteBvh(*Parse(Base()).value);
  std::string text = Patch(Base(), "HIERARCHY", "hierarchy");
  text = Patch(text, "Frame Time: ", "Frame time:");
  text = Patch(text, "Frames: 2", "Frames : 2");
  text = Patch(text, "MOTION\n", "MOTION ");
  text = Patch(text, "End Site", "end site");
  const auto r = Parse(text);
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(WriteBvh(*r.value), expected);
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "Frames: 2", "Frame: 2")), DiagCode::kBvhUnexpectedToken, 17, 1));
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "Frame Time: ", "FrameTime: ")), DiagCode::kBvhUnexpectedToken, 18, 1));
}

// 4.1 #21 and #22
TEST(BvhReader, MotionNumberSpellings) {
  const std::string row = "0 1 2 3 4 5 6 7 8";
  for (const char* bad : {"1.#QNAN", "-1.#IND", "1.#INF", "0x1p3", "1,5", "1,000", "--1", "e5"}) {
    EXPECT_TRUE(Fails(Parse(Patch(Base(), row, std::string("0 1 2 3 ") + bad + " 5 6 7 8")), DiagCode::kBvhBadNumber, 19, 9)) << bad;
  }
  for (const char* nonfinite : {"1e+400", "nan", "inf", "-inf", "NaN", "infinity"}) {
    EXPECT_TRUE(Fails(Parse(Patch(Base(), row, std::string("0 1 2 3 ") + nonfinite + " 5 6 7 8")), DiagCode::kBvhNonFinite, 19, 9)) << nonfinite;
  }
  const auto r = Parse(Patch(Base(), row, "-0 .5 5. +2 1e2 1E-2 0 0 0"));
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_TRUE(std::signbit(r.value->motion[0]));
  EXPECT_EQ(r.value->motion[1], 0.5);
  EXPECT_EQ(r.value->motion[2], 5.0);
  EXPECT_EQ(r.value->motion[3], 2.0);
  EXPECT_EQ(r.value->motion[4], 100.0);
  EXPECT_EQ(r.value->motion[5], 0.01);
}

TEST(BvhReader, MotionValuesMatchCorrectlyRoundedParse) {
  std::string text = "HIERARCHY\nROOT A\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xrotation Yrotation Zrotation\n}\nMOTION\nFrames: 4000\nFrame Time: 0.1\n";
  std::vector<std::string> spelled;
  uint64_t state = 88172645463325252ull;
  auto next = [&] {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return state;
  };
  for (int i = 0; i < 12000; ++i) {
    const int digits = 1 + static_cast<int>(next() % 19);
    std::string number = (next() & 1) ? "-" : "";
    std::string mantissa;
    for (int d = 0; d < digits; ++d) mantissa += static_cast<char>('0' + next() % 10);
    const size_t dot = next() % (mantissa.size() + 1);
    if (dot == mantissa.size() && (next() & 1)) {
      number += mantissa;
    } else {
      number += mantissa.substr(0, dot) + "." + mantissa.substr(dot);
    }
    spelled.push_back(number);
    text += number + ((i % 3 == 2) ? "\n" : " ");
  }
  const auto r = Parse(text);
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  ASSERT_EQ(r.value->motion.size(), spelled.size());
  for (size_t i = 0; i < spelled.size(); ++i) {
    double expected = 0;
    const std::string& s = spelled[i];
    std::from_chars(s.data(), s.data() + s.size(), expected);
    ASSERT_EQ(std::memcmp(&expected, &r.value->motion[i], sizeof(double)), 0) << s;
  }
}

// 4.1 #23: extreme and gimbal-edge angles against the explicit matrix product.
TEST(BvhReader, ExtremeAnglesMatchMatrixProduct) {
  for (const char* angles : {"720 -720 90", "180 -180 90", "90 90 90", "-90 45 -90", "1e-300 360 270"}) {
    const auto r = Parse(Patch(Base(), "0 1 2 3 4 5 6 7 8", std::string("0 1 2 ") + angles + " 6 7 8"));
    ASSERT_TRUE(r.ok());
    const auto m = ToCanonical(*r.value);
    ASSERT_TRUE(m.ok());
    const double* v = r.value->motion.data();
    const Mat3 expected = AxisRotation(2, v[3] * kDegToRad) * AxisRotation(0, v[4] * kDegToRad) * AxisRotation(1, v[5] * kDegToRad);
    EXPECT_TRUE(test::QuatNear(m.value->clip.rotations[0], Quat(expected), 1e-14)) << angles;
  }
  const auto huge = Parse(Patch(Base(), "0 1 2 3 4 5 6 7 8", "0 1 2 1e30 4 5 6 7 8"));
  ASSERT_TRUE(huge.ok());
  const auto m = ToCanonical(*huge.value, "t.bvh");
  ASSERT_TRUE(m.ok());
  EXPECT_TRUE(Has(m.diagnostics, Severity::kWarning, DiagCode::kBvhExtremeValue, 2, 1));
  EXPECT_TRUE(m.value->clip.rotations[0].coeffs().allFinite());
}

// ClipFrames::kFirst converts frame 0 alone but warns of extreme rotations in any frame, as the
// whole conversion does.
TEST(BvhReader, FirstFrameConversionWarnsOfExtremeRotationsInLaterFrames) {
  const auto r = Parse(Patch(Base(), "1 2 3 4 5 6 7 8 9", "1 2 3 4 5 6 7 -2e7 9"));
  ASSERT_TRUE(r.ok());
  const auto whole = ToCanonical(*r.value, "t.bvh");
  const auto first = ToCanonical(*r.value, "t.bvh", ClipFrames::kFirst);
  ASSERT_TRUE(whole.ok() && first.ok());
  EXPECT_TRUE(Has(first.diagnostics, Severity::kWarning, DiagCode::kBvhExtremeValue, 6));
  EXPECT_EQ(first.diagnostics.FormatAll(), whole.diagnostics.FormatAll());
  EXPECT_NE(first.diagnostics.FormatAll().find("frame 1"), std::string::npos) << first.diagnostics.FormatAll();
  EXPECT_EQ(first.value->clip.frame_count, 1);
  EXPECT_EQ(first.value->clip.rotations.size(), 2u);
}

// BvhParseOptions::rows = kFirst stores row 0 alone, yet what the conversion reports of later
// rows (extreme rotations, in frame then joint order; not of translations) is the same as from
// the whole document, and so is frame 0.
TEST(BvhReader, FirstRowOnlyParseReportsAsTheWholeDocument) {
  std::string text = Patch(Base(), "Frames: 2", "Frames: 6");
  text = Patch(text, "1 2 3 4 5 6 7 8 9\n",
               "1 2 3 4 5 6 7 8 9\n"
               "1 2 3 4 5 6 7 8 -3e6\n"              // frame 2: Chest Yrotation
               "5e9 2 3 4 5 6 7 8 9\n"               // frame 3: a translation, not warned of
               "1 2 3 -4e6 7e6 6 7 8 -9e6\n"        // frame 4: Hips (its first rotation), Chest again
               "1 2 3 4 -8e7 6 2e8 8 9\n");          // frame 5: nothing new
  const auto whole = Parse(text);
  BvhParseOptions first_options;
  first_options.rows = ClipFrames::kFirst;
  const auto first = ParseBvh(text, "t.bvh", first_options);
  ASSERT_TRUE(whole.ok() && first.ok()) << first.diagnostics.FormatAll();
  EXPECT_EQ(first.value->frame_count, 6);
  EXPECT_TRUE(first.value->first_row_only);
  EXPECT_EQ(first.value->motion, std::vector<double>(whole.value->motion.begin(), whole.value->motion.begin() + 9));
  EXPECT_EQ(first.value->first_huge_frame, (std::vector<int64_t>{3, -1, -1, 4, 4, -1, 5, -1, 2}));
  EXPECT_EQ(first.diagnostics.FormatAll(), whole.diagnostics.FormatAll());

  const auto from_whole = ToCanonical(*whole.value, "t.bvh");
  const auto from_first = ToCanonical(*first.value, "t.bvh", ClipFrames::kFirst);
  ASSERT_TRUE(from_whole.ok() && from_first.ok()) << from_first.diagnostics.FormatAll();
  const std::string report = from_first.diagnostics.FormatAll();
  EXPECT_EQ(report, from_whole.diagnostics.FormatAll());
  const size_t chest = report.find("joint 'Chest' frame 2: rotation of -3e+06 ");
  const size_t hips = report.find("joint 'Hips' frame 4: rotation of -4e+06 ");
  EXPECT_NE(chest, std::string::npos) << report;
  EXPECT_NE(hips, std::string::npos) << report;
  EXPECT_LT(chest, hips) << report;
  EXPECT_EQ(report.find("frame 3"), std::string::npos) << report;
  EXPECT_EQ(from_first.value->clip.frame_count, 1);
  for (size_t j = 0; j < 2; ++j) {
    EXPECT_EQ(std::memcmp(&from_first.value->clip.rotations[j], &from_whole.value->clip.rotations[j], sizeof(Quat)), 0) << j;
  }
}

// The row limit holds when rows are not stored, at the same place.
TEST(BvhReader, FirstRowOnlyParseKeepsTheRowLimit) {
  Limits limits;
  limits.max_frames = 1;
  BvhParseOptions options;
  options.limits = limits;
  options.rows = ClipFrames::kFirst;
  const std::string text = Patch(Base(), "Frames: 2", "Frames: 1");  // the declared count is checked first
  const auto first = ParseBvh(text, "t.bvh", options);
  EXPECT_TRUE(Fails(first, DiagCode::kLimitExceeded, 20, 1));
  const auto whole = Parse(text, false, limits);
  EXPECT_TRUE(Fails(whole, DiagCode::kLimitExceeded, 20, 1));
  EXPECT_EQ(first.diagnostics.FormatAll(), whole.diagnostics.FormatAll());
}

// A document built in code may hold a non-finite value (ParseBvh rejects them): kFirst then
// converts every frame, so that Clip::Validate still finds it.
TEST(BvhReader, FirstFrameConversionOfANonFiniteDocumentIsWhole) {
  auto r = Parse(Base());
  ASSERT_TRUE(r.ok());
  r.value->motion[r.value->channel_count + 4] = std::numeric_limits<double>::quiet_NaN();  // frame 1, Hips Xrotation
  const auto first = ToCanonical(*r.value, "t.bvh", ClipFrames::kFirst);
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first.value->clip.frame_count, 2);
  EXPECT_EQ(first.value->clip.Validate(first.value->skeleton), "clip has non-finite values");
  r.value->motion[r.value->channel_count + 4] = 5.0;
  const auto finite = ToCanonical(*r.value, "t.bvh", ClipFrames::kFirst);
  ASSERT_TRUE(finite.ok());
  EXPECT_EQ(finite.value->clip.frame_count, 1);
}

// 4.1 #24
TEST(BvhReader, DegenerateFiles) {
  EXPECT_TRUE(Fails(Parse(""), DiagCode::kBvhUnexpectedEof, 1, 1));
  EXPECT_TRUE(Fails(Parse(" \n\t\n"), DiagCode::kBvhUnexpectedEof, 3, 1));
  EXPECT_TRUE(Fails(Parse("HIERARCHY\n"), DiagCode::kBvhNoRoot, 2, 1));
  EXPECT_TRUE(Fails(Parse(Base().substr(0, Base().find("MOTION"))), DiagCode::kBvhMissingMotion, 16, 1));
  EXPECT_TRUE(Fails(Parse("MOTION\nFrames: 0\nFrame Time: 0.1\n" + Base()), DiagCode::kBvhUnexpectedToken, 1, 1));
  std::string binary;
  uint32_t state = 12345;
  for (int i = 0; i < 4096; ++i) {
    state = state * 1664525u + 1013904223u;
    binary += static_cast<char>((state >> 24) | 1);
  }
  const auto random = Parse(binary);
  EXPECT_FALSE(random.value);
  EXPECT_TRUE(random.diagnostics.HasErrors());
  Limits small;
  small.max_bytes = 100;
  EXPECT_TRUE(Fails(Parse(Base(), false, small), DiagCode::kLimitExceeded, 1, 1));
  const auto dir = LoadBvhFile(test::OwnData().string() + "/bvh.bvh", {});
  EXPECT_FALSE(dir.value);
  EXPECT_EQ(dir.diagnostics.items()[0].code, DiagCode::kIo);
}

// 4.1 #25
TEST(BvhReader, ConcatenatedFilesStopAtSecondHierarchy) {
  const auto r = Parse(Base() + Base());
  ASSERT_TRUE(Warns(r, DiagCode::kBvhTrailingData, 21, 1));
  EXPECT_EQ(r.value->frame_count, 2);
  EXPECT_TRUE(Fails(Parse(Base() + Base(), true), DiagCode::kBvhTrailingData, 21, 1));
}

// 4.1 #26
TEST(BvhReader, HugeTokensAndLinesAreBounded) {
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "\tOFFSET 0 0 0", "\tOFFSET 0 0 " + std::string(100000, '1'))), DiagCode::kLimitExceeded, 4, 13));
  std::string long_row;
  for (int i = 0; i < 200000; ++i) long_row += "1 ";
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "0 1 2 3 4 5 6 7 8", long_row)), DiagCode::kBvhChannelCount, 19, 19));
}

// 4.1 #27 and #28
TEST(BvhReader, MixedOrdersAndSixChannelJointsAreKept) {
  const auto r = ParseBvh(test::ReadText(test::OwnData() / "bvh" / "rotation_orders.bvh"), "t.bvh", {});
  ASSERT_TRUE(r.ok());
  const char* listed[] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};
  for (int k = 0; k < 6; ++k) {
    const auto& channels = r.value->joints[static_cast<size_t>(k + 1)].channels;
    ASSERT_EQ(channels.size(), 3u);
    for (int a = 0; a < 3; ++a) EXPECT_EQ(BvhChannelName(channels[static_cast<size_t>(a)])[0], listed[k][a]);
  }
  EXPECT_TRUE(Fails(Parse(Patch(Base(), "CHANNELS 3 Zrotation Xrotation Yrotation",
                                "CHANNELS 9 Xposition Yposition Zposition Zrotation Xrotation Yrotation Xscale Yscale Zscale")),
                    DiagCode::kBvhBadChannelCount, 9, 12));
}

// 4.1 #29
TEST(BvhReader, CommentsAndBlankLinesInHierarchy) {
  const auto r = Parse(Patch(Patch(Base(), "\tJOINT Chest", "\n\n# exported by tool\n\t// another\n\tJOINT Chest"), "Frame Time: 0.0333333\n",
                             "Frame Time: 0.0333333\n\n"));
  ASSERT_TRUE(Warns(r, DiagCode::kBvhComment, 8, 1));
  EXPECT_EQ(r.diagnostics.items()[0].count, 2u);
  EXPECT_EQ(WriteBvh(*r.value), WriteBvh(*Parse(Base()).value));
}

// 4.1 #30
TEST(BvhReader, ZeroEndSitesAndHugeOffsets) {
  const auto zero = Parse(Patch(Base(), "\t\t\tOFFSET 0 3 0", "\t\t\tOFFSET 0 0 0"));
  ASSERT_TRUE(zero.ok());
  const auto huge = Parse(Patch(Base(), "\t\tOFFSET 0 5 0", "\t\tOFFSET 1e38 -1e38 1e38"));
  ASSERT_TRUE(Warns(huge, DiagCode::kBvhExtremeValue, 8, 10));
  const auto m = ToCanonical(*huge.value);
  ASSERT_TRUE(m.ok());
  std::vector<Vec3> joints, sites;
  FramePositions(m.value->skeleton, m.value->clip, 1, joints, sites);
  EXPECT_TRUE(joints[1].allFinite() && sites[0].allFinite());
}

TEST(BvhCanonical, PositionChannelsReplaceOffsetAndComposeInListedOrder) {
  const auto r = Parse(Base());
  const auto m = ToCanonical(*r.value);
  ASSERT_TRUE(m.ok());
  const Clip& clip = m.value->clip;
  EXPECT_EQ(clip.translation_animated, (std::vector<uint8_t>{1, 0}));
  EXPECT_EQ(clip.translation_track, (std::vector<int32_t>{0, -1}));  // the offset is no track
  EXPECT_EQ(clip.translation_keys.size(), static_cast<size_t>(clip.frame_count));
  EXPECT_EQ(clip.translation(1, 0), Vec3(1, 2, 3));  // replaces OFFSET 0 0 0
  EXPECT_EQ(clip.translation(1, 1), Vec3(0, 5, 0));
  const Mat3 expected = AxisRotation(2, 7 * kDegToRad) * AxisRotation(0, 8 * kDegToRad) * AxisRotation(1, 9 * kDegToRad);
  EXPECT_TRUE(test::QuatNear(clip.rotations[clip.index(1, 1)], Quat(expected), 1e-15));
  EXPECT_EQ(m.value->skeleton.end_sites.size(), 1u);
  EXPECT_EQ(m.value->skeleton.end_sites[0].offset, Vec3(0, 3, 0));
  EXPECT_FALSE(m.value->skeleton.coords.unit_known());
  EXPECT_EQ(m.value->skeleton.coords.unit_origin, Origin::kUnknown);
  EXPECT_EQ(m.value->skeleton.coords.axes_origin, Origin::kUnknown);
}

TEST(BvhCanonical, QuaternionTracksStayInOneHemisphere) {
  std::string text = Patch(Base(), "Frames: 2", "Frames: 37");
  text = text.substr(0, text.find("0 1 2 3"));
  for (int f = 0; f < 37; ++f) text += "0 0 0 " + std::to_string(f * 20) + " 0 0 0 0 0\n";
  const auto m = ToCanonical(*Parse(text).value);
  ASSERT_TRUE(m.ok());
  for (int64_t f = 1; f < 37; ++f) {
    EXPECT_GE(m.value->clip.rotations[m.value->clip.index(f, 0)].coeffs().dot(m.value->clip.rotations[m.value->clip.index(f - 1, 0)].coeffs()), 0.0);
  }
}

// The frames are converted in ranges on several threads: the clip must be the same bit for bit
// whatever the thread count, and the hemisphere continuous across the ranges' seams.
TEST(BvhCanonical, ThreadsGiveTheSameClip) {
  constexpr int kFrames = 3001;  // several ranges of frames, the last one short
  std::string text = Patch(Base(), "Frames: 2", "Frames: " + std::to_string(kFrames));
  text = text.substr(0, text.find("0 1 2 3"));
  for (int f = 0; f < kFrames; ++f) {
    // Turns past 180 degrees (a hemisphere flip) every 26 frames or so, at varied phases.
    text += std::to_string(f * 0.01) + " 1 2 " + std::to_string(f * 7) + " " + std::to_string((f * 13) % 360) + " 3 " +
            std::to_string(-f * 11) + " 4 " + std::to_string(f % 90) + "\n";
  }
  const auto r = Parse(text);
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  const auto one = ToCanonical(*r.value, "t.bvh", ClipFrames::kAll, 1);
  ASSERT_TRUE(one.ok());
  const Clip& reference = one.value->clip;
  ASSERT_EQ(reference.frame_count, kFrames);
  for (int threads : {2, 3, 0}) {
    const auto many = ToCanonical(*r.value, "t.bvh", ClipFrames::kAll, threads);
    ASSERT_TRUE(many.ok());
    const Clip& clip = many.value->clip;
    ASSERT_EQ(clip.rotations.size(), reference.rotations.size());
    ASSERT_EQ(clip.translation_keys.size(), reference.translation_keys.size());
    EXPECT_EQ(std::memcmp(clip.rotations.data(), reference.rotations.data(), clip.rotations.size() * sizeof(Quat)), 0)
        << threads << " threads";
    ASSERT_EQ(clip.translation_track, reference.translation_track);
    EXPECT_EQ(std::memcmp(clip.translation_keys.data(), reference.translation_keys.data(), clip.translation_keys.size() * sizeof(Vec3)), 0)
        << threads << " threads";
  }
  int negative_w = 0;
  for (int64_t f = 1; f < kFrames; ++f) {
    const Quat& q = reference.rotations[reference.index(f, 1)];
    EXPECT_GE(q.coeffs().dot(reference.rotations[reference.index(f - 1, 1)].coeffs()), 0.0) << "frame " << f;
    const double z = f * 7 * kDegToRad, x = ((f * 13) % 360) * kDegToRad, y = 3 * kDegToRad;
    const Mat3 expected = AxisRotation(2, -f * 11 * kDegToRad) * AxisRotation(0, 4 * kDegToRad) * AxisRotation(1, (f % 90) * kDegToRad);
    EXPECT_TRUE(test::QuatNear(q, Quat(expected), 1e-12)) << "frame " << f;
    const Mat3 root = AxisRotation(2, z) * AxisRotation(0, x) * AxisRotation(1, y);
    EXPECT_TRUE(test::QuatNear(reference.rotations[reference.index(f, 0)], Quat(root), 1e-12)) << "frame " << f;
    negative_w += q.w() < 0;
  }
  // Continuity keeps the turning joint on the w < 0 side for about half the clip: the seams
  // between ranges are crossed with flipped rotations too.
  EXPECT_GT(negative_w, kFrames / 4);
}

// The hemisphere is made continuous in batches on the threads and joined after: the clip must
// be what the one pass over the frames (Clip::MakeHemisphereContinuous) makes of the frames'
// rotations as each comes alone, bit for bit, with flips at and around the batches' seams and
// NaN rows (a dot that is neither < 0 nor > 0: the frame keeps its sign, whatever came before).
TEST(BvhCanonical, HemisphereIsTheOnePassOnesAcrossBatches) {
  constexpr int kFrames = 203;  // 12 batches of 16 and a short one
  std::string text = Patch(Base(), "Frames: 2", "Frames: " + std::to_string(kFrames));
  text = text.substr(0, text.find("0 1 2 3"));
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> angle(-400, 400);  // a flip about every other frame
  for (int f = 0; f < kFrames; ++f) {
    text += "0 0 0";
    for (int c = 0; c < 6; ++c) text += " " + std::to_string(angle(rng));
    text += "\n";
  }
  auto parsed = Parse(text);
  ASSERT_TRUE(parsed.ok()) << parsed.diagnostics.FormatAll();
  BvhDocument doc = std::move(*parsed.value);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int f : {15, 16, 33, 47, 48, 100, 202}) doc.motion[static_cast<size_t>(f) * doc.channel_count + 6] = nan;  // joint 1
  doc.motion[64 * doc.channel_count + 3] = nan;  // the root, at a batch's start
  // Each frame alone: its rotations as they come, then the one pass over all of them.
  Clip reference;
  for (int f = 0; f < kFrames; ++f) {
    BvhDocument one = doc;
    one.frame_count = 1;
    one.motion.assign(doc.motion.begin() + static_cast<ptrdiff_t>(f * doc.channel_count),
                      doc.motion.begin() + static_cast<ptrdiff_t>((f + 1) * doc.channel_count));
    const auto alone = ToCanonical(one, "t.bvh", ClipFrames::kAll, 1);
    ASSERT_TRUE(alone.ok());
    if (f == 0) reference = alone.value->clip;
    else reference.rotations.insert(reference.rotations.end(), alone.value->clip.rotations.begin(), alone.value->clip.rotations.end());
  }
  reference.frame_count = kFrames;
  reference.MakeHemisphereContinuous();
  int flipped = 0;
  for (int f = 1; f < kFrames; ++f) flipped += reference.rotations[reference.index(f, 1)].w() < 0;
  EXPECT_GT(flipped, kFrames / 8);  // the seams are crossed with flipped rotations
  for (int threads : {1, 2, 3}) {
    const auto whole = ToCanonical(doc, "t.bvh", ClipFrames::kAll, threads);
    ASSERT_TRUE(whole.ok());
    const Clip& clip = whole.value->clip;
    ASSERT_EQ(clip.rotations.size(), reference.rotations.size());
    for (size_t i = 0; i < clip.rotations.size(); ++i) {
      ASSERT_EQ(std::memcmp(&clip.rotations[i], &reference.rotations[i], sizeof(Quat)), 0)
          << threads << " threads, frame " << i / 2 << " joint " << i % 2;
    }
  }
}

// ToCanonical of a document it may consume gives its rows' memory back range by range: the clip
// is the one of the document kept whole, and the document keeps all but its rows.
TEST(BvhCanonical, ConsumingTheRowsGivesTheSameClip) {
  constexpr int kFrames = 2000;  // rows over many pages, in several ranges
  std::string text = Patch(Base(), "Frames: 2", "Frames: " + std::to_string(kFrames));
  text = text.substr(0, text.find("0 1 2 3"));
  for (int f = 0; f < kFrames; ++f) {
    text += std::to_string(f) + " 0 " + std::to_string(-f) + " " + std::to_string(f * 3) + " 5 " + std::to_string(f % 170) +
            " 1 " + std::to_string(f * 9) + " 2\n";
  }
  const auto r = Parse(text);
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  const auto kept = ToCanonical(*r.value, "t.bvh", ClipFrames::kAll, 2);
  BvhDocument consumed = *r.value;
  const auto released = ToCanonical(std::move(consumed), "t.bvh", ClipFrames::kAll, 2);
  ASSERT_TRUE(kept.ok());
  ASSERT_TRUE(released.ok());
  const Clip& a = kept.value->clip;
  const Clip& b = released.value->clip;
  ASSERT_EQ(b.frame_count, kFrames);
  ASSERT_EQ(b.rotations.size(), a.rotations.size());
  EXPECT_EQ(std::memcmp(b.rotations.data(), a.rotations.data(), a.rotations.size() * sizeof(Quat)), 0);
  ASSERT_EQ(b.translation_track, a.translation_track);
  ASSERT_EQ(b.translation_keys.size(), a.translation_keys.size());
  EXPECT_EQ(std::memcmp(b.translation_keys.data(), a.translation_keys.data(), a.translation_keys.size() * sizeof(Vec3)), 0);
  EXPECT_EQ(b.translation(kFrames - 1, 0), Vec3(kFrames - 1, 0, -(kFrames - 1)));
  EXPECT_TRUE(consumed.motion.empty());
  EXPECT_EQ(consumed.frame_count, kFrames);
  EXPECT_EQ(consumed.joints.size(), 2u);
  EXPECT_EQ(consumed.frame_time_text, r.value->frame_time_text);
}

TEST(BvhCanonical, FrameRateDetection) {
  const std::pair<const char*, FrameRate> cases[] = {
      {"0.0083333", FrameRate::Rational(120, 1)},
      {"0.0333333", FrameRate::Rational(30, 1)},
      {"0.041708", FrameRate::Rational(24000, 1001)},
      {".0083333", FrameRate::Rational(120, 1)},
  };
  for (const auto& [text, rate] : cases) {
    const auto r = Parse(Patch(Base(), "Frame Time: 0.0333333", std::string("Frame Time: ") + text));
    ASSERT_TRUE(r.ok());
    const auto m = ToCanonical(*r.value);
    EXPECT_EQ(m.value->clip.rate.num, rate.num) << text;
    EXPECT_EQ(m.value->clip.rate.den, rate.den) << text;
    EXPECT_EQ(m.value->clip.frame_time_s, r.value->frame_time_s);
  }
}

TEST(BvhWriter, KeepFramesIsValueExact) {
  auto r = Parse(Base());
  BvhDocument doc = *r.value;
  KeepFrames(doc, 1, 2);
  EXPECT_EQ(doc.frame_count, 1);
  EXPECT_EQ(doc.motion, (std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8, 9}));
  const std::string text = WriteBvh(doc);
  EXPECT_NE(text.find("Frames: 1\nFrame Time: 0.0333333\n1 2 3 4 5 6 7 8 9\n"), std::string::npos) << text;
  KeepFrames(doc, 5, 9);
  EXPECT_EQ(doc.frame_count, 0);
  EXPECT_TRUE(doc.motion.empty());
}

TEST(BvhWriter, UsesTabsAndShortestNumbers) {
  auto r = Parse(Patch(Base(), "0 1 2 3 4 5 6 7 8", "0.1 1.000 2e0 -0.0 0.30000000000000004 5 6 7 8"));
  ASSERT_TRUE(r.ok());
  const std::string text = WriteBvh(*r.value);
  EXPECT_NE(text.find("\n\tJOINT Chest\n\t{\n\t\tOFFSET 0 5 0\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\n0.1 1 2 -0 0.30000000000000004 5 6 7 8\n"), std::string::npos) << text;
}

TEST(BvhFromCanonical, ReordersJointsDepthFirstAndSanitizesNames) {
  Motion m;
  m.skeleton.AddJoint("root", -1, {});
  Transform t;
  t.translation = Vec3(1, 0, 0);
  m.skeleton.AddJoint("a b", 0, t);
  m.skeleton.AddJoint("c", 0, t);
  m.skeleton.AddJoint("{a}", 1, t);
  m.clip = Clip::AtRest(m.skeleton, 2, 0.5);
  m.clip.rotations[m.clip.index(1, 3)] = QuatFromEuler(Vec3(0.1, 0.2, 0.3), EulerOrder::kXYZ);
  Diagnostics d;
  const BvhDocument doc = FromCanonical(m, {}, d);
  ASSERT_EQ(doc.joints.size(), 4u);
  EXPECT_EQ(doc.joints[1].name, "a_b");
  EXPECT_EQ(doc.joints[2].name, "_a_");
  EXPECT_EQ(doc.joints[2].parent, 1);
  EXPECT_EQ(doc.joints[3].name, "c");
  const auto back = ToCanonical(*Parse(WriteBvh(doc)).value);
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(test::QuatNear(back.value->clip.rotations[back.value->clip.index(1, 2)], m.clip.rotations[m.clip.index(1, 3)], 1e-14));
  bool renamed = false;
  for (const Diagnostic& item : d.items()) renamed |= item.severity == Severity::kWarning && item.code == DiagCode::kLossy;
  EXPECT_TRUE(renamed);
}

}  // namespace
}  // namespace mocap::formats
