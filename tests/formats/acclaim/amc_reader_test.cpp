// SPDX-License-Identifier: MIT
// AMC reader (frame numbers, bone order, missing bones, hostile values) and the canonical
// conventions of ToCanonical (axis frames, dof orders, root order/axis, translation dofs, units).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "acclaim_test_util.h"
#include "first_frame_load.h"
#include "mocap/formats/asf_amc.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "test_data.h"
#include "test_math.h"

namespace mocap::formats {
namespace {

// Positions computed by hand are exact up to double rounding of sin/cos.
constexpr double kHandTol = 1e-12;

using test_util::HasDiag;

const char* kTwoBones =
    ":version 1.10\n:name t\n:root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n"
    ":bonedata\n  begin\n    name a\n    direction 0 1 0\n    length 2\n    axis 0 0 0 XYZ\n    dof rx rz\n  end\n"
    "  begin\n    name b\n    direction 1 0 0\n    length 1\n    axis 0 0 0 XYZ\n  end\n"
    ":hierarchy\n  begin\n    root a\n    a b\n  end\n";

AsfDocument TwoBones() { return *ParseAsf(kTwoBones, "t.asf", {}).value; }

ParseResult<AmcDocument> Amc(const std::string& text, AsfAmcParseOptions options = {}) {
  static const AsfDocument asf = TwoBones();
  return ParseAmc(text, "t.amc", asf, options);
}

// True when reading `text` against TwoBones() reports `code` of `severity` on `line`.
::testing::AssertionResult AmcReports(const std::string& text, DiagCode code, uint32_t line, Severity severity) {
  return HasDiag(Amc(text).diagnostics, code, line, severity);
}

Motion Canonical(const std::string& asf_text, const std::string& amc_text) {
  auto asf = ParseAsf(asf_text, "t.asf", {});
  EXPECT_TRUE(asf.ok()) << asf.diagnostics.FormatAll();
  auto amc = ParseAmc(amc_text, "t.amc", *asf.value, {});
  EXPECT_TRUE(amc.ok()) << amc.diagnostics.FormatAll();
  auto m = ToCanonical(*asf.value, &*amc.value, FrameRate::Rational(120, 1));
  EXPECT_TRUE(m.ok()) << m.diagnostics.FormatAll();
  return *m.value;
}

std::vector<Vec3> Sites(const Motion& m, int64_t frame) {
  std::vector<Vec3> joints, sites;
  FramePositions(m.skeleton, m.clip, frame, joints, sites);
  return sites;
}

TEST(AmcReader, ReadsBoneLinesInAnyOrder) {
  auto r = Amc(":FULLY-SPECIFIED\n:DEGREES\n1\na 1 2\nroot 1 2 3 4 5 6\n2\nroot 7 8 9 10 11 12\na 3 4\n");
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  const AmcDocument& d = *r.value;
  EXPECT_TRUE(d.fully_specified);
  EXPECT_EQ(d.angle_unit, AngleUnit::kDegrees);
  ASSERT_EQ(d.frame_count(), 2);
  ASSERT_EQ(d.values_per_frame, 8u);
  EXPECT_EQ(d.values[0], 1.0);   // root TX of frame 1
  EXPECT_EQ(d.values[6], 1.0);   // a rx of frame 1
  EXPECT_EQ(d.values[8 + 7], 4.0);
  EXPECT_EQ(d.line_order, (std::vector<uint32_t>{1, 0}));
  EXPECT_TRUE(r.diagnostics.empty()) << r.diagnostics.FormatAll();
}

TEST(AmcReader, AcceptsCaseVariantsAndTrailingSpace) {
  auto r = Amc(":fully-specified  \n:degrees\t\r\n1\r\nroot 1 2 3 4 5 6 \t\r\na\t1 2\r\n");
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.value->values[7], 2.0);
}

TEST(AmcReader, WarnsOnFrameNumbersButKeepsFileOrder) {
  auto r = Amc("0\nroot 0 0 0 0 0 0\na 0 0\n5\nroot 1 0 0 0 0 0\na 0 0\n4294967295\nroot 2 0 0 0 0 0\na 0 0\n");
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.value->frame_count(), 3);
  EXPECT_EQ(r.value->frame_labels[2], 4294967295);
  EXPECT_EQ(r.value->values[16], 2.0);
  EXPECT_TRUE(HasDiag(r.diagnostics, DiagCode::kAmcFrameNumber, 1, Severity::kWarning));
  EXPECT_TRUE(HasDiag(r.diagnostics, DiagCode::kAmcFrameNumber, 4, Severity::kWarning));
  EXPECT_TRUE(AmcReports("1\nroot 0 0 0 0 0 0\n99999999999999999999\n",
                         DiagCode::kAmcFrameNumber, 3, Severity::kError));
  EXPECT_TRUE(AmcReports("1\nroot 0 0 0 0 0 0\n12.5\n", DiagCode::kAmcFrameNumber, 3, Severity::kError));
}

TEST(AmcReader, HoldsTheValuesOfAMissingBone) {
  auto r = Amc("1\nroot 0 0 0 0 0 0\na 10 20\n2\nroot 0 0 0 0 0 0\n3\nroot 0 0 0 0 0 0\na 30 40\n");
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.value->values[8 + 6], 10.0);
  EXPECT_EQ(r.value->values[8 + 7], 20.0);
  EXPECT_EQ(r.value->values[16 + 6], 30.0);
  EXPECT_TRUE(HasDiag(r.diagnostics, DiagCode::kAmcMissingBone, 4, Severity::kWarning));
  auto first = Amc("1\nroot 0 0 0 0 0 0\n");
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first.value->values[6], 0.0);
  AsfAmcParseOptions strict;
  strict.strict = true;
  EXPECT_FALSE(Amc("1\nroot 0 0 0 0 0 0\n", strict).ok());
}

TEST(AmcReader, RejectsValueCountMismatch) {
  EXPECT_TRUE(AmcReports("1\nroot 0 0 0 0 0 0\na 1\n", DiagCode::kAmcValueCount, 3, Severity::kError));
  auto many = Amc("1\nroot 0 0 0 0 0 0\na 1 2 3\n");
  ASSERT_TRUE(HasDiag(many.diagnostics, DiagCode::kAmcValueCount, 3, Severity::kError));
  EXPECT_EQ(many.diagnostics.items()[0].where.column, 7u);
  EXPECT_TRUE(AmcReports("1\nroot 0 0 0 0 0 0\na 1 2\nb 5\n", DiagCode::kAmcValueCount, 4, Severity::kError));
  auto bare = Amc("1\nroot 0 0 0 0 0 0\na 1 2\nb\n");
  EXPECT_TRUE(bare.ok()) << bare.diagnostics.FormatAll();
}

TEST(AmcReader, RejectsBadNumbers) {
  for (const char* bad : {"x", "nan", "1e400", "1,5", "1.#IND", "--1", "inf"}) {
    auto r = Amc(std::string("1\nroot 0 0 0 0 0 0\na 1 ") + bad + "\n");
    ASSERT_TRUE(HasDiag(r.diagnostics, DiagCode::kAmcBadNumber, 3, Severity::kError)) << bad;
    EXPECT_EQ(r.diagnostics.items()[0].where.column, 5u) << bad;
  }
  auto plus = Amc("1\nroot +1 0 0 0 0 0\na 1 2\n");
  ASSERT_TRUE(plus.ok()) << plus.diagnostics.FormatAll();
  EXPECT_EQ(plus.value->values[0], 1.0);
}

TEST(AmcReader, RejectsUnknownAndDuplicateBonesAndEmptyFiles) {
  EXPECT_TRUE(AmcReports("1\nroot 0 0 0 0 0 0\nghost 1 2\n", DiagCode::kAmcUnknownBone, 3, Severity::kError));
  EXPECT_TRUE(AmcReports("1\nroot 0 0 0 0 0 0\na 1 2\na 1 2\n", DiagCode::kAmcDuplicateBone, 4, Severity::kError));
  EXPECT_TRUE(AmcReports(":FULLY-SPECIFIED\n:DEGREES\n", DiagCode::kAmcEmpty, 2, Severity::kError));
  EXPECT_TRUE(AmcReports(":DEGREES\nroot 0 0 0 0 0 0\n", DiagCode::kAmcSyntax, 2, Severity::kError));
}

// Frames after the first are read by a faster path (the first frame's bone order, plain
// decimals); every value must still be the correctly rounded double of its text, here strtod's.
TEST(AmcReader, LaterFramesReadNumbersLikeStrtod) {
  const std::vector<std::vector<std::string>> groups = {
      {"-12.345678", "0.1", "+1.5", "3.64024e-015", ".5", "5.", "-0", "1E3"},
      {"1.23456789012345678", "123456789012345", "1234567890123456", "00012.500", "-.25", "0.000000000000001",
       "9007199254740993", "-999999999999999"}};
  for (const auto& g : groups) {
    const std::string root = "root " + g[0] + " " + g[1] + "\t" + g[2] + "  " + g[3] + " " + g[4] + " " + g[5];
    const std::string a = "a\t" + g[6] + " " + g[7] + " \t";
    std::string text;
    for (int f = 1; f <= 3; ++f) text += std::to_string(f) + "\r\n" + root + "\r\n" + a + "\r\n";
    auto r = Amc(text);
    ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
    ASSERT_EQ(r.value->values.size(), 24u);
    for (size_t f = 0; f < 3; ++f) {
      for (size_t i = 0; i < 8; ++i) {
        const double expected = std::strtod(g[i].c_str(), nullptr);
        const double got = r.value->values[f * 8 + i];
        EXPECT_EQ(std::memcmp(&got, &expected, sizeof got), 0) << "frame " << f + 1 << " '" << g[i] << "': " << got;
      }
    }
  }
}

// A bad frame reports the same diagnostics (code, column, message) as the third frame, where
// the faster path sees it first, as in the first frame, which the general path reads.
TEST(AmcReader, LaterFramesReportLikeTheFirst) {
  const std::string good = "root 0 0 0 0 0 0\na 1 2\n";
  std::vector<std::string> bodies;
  for (const char* bad : {"a 1 1e400", "a 1 x", "a nan 2", "a 1,5 2", "a --1 2", "a 1 inf", "a 1 2 3", "a 1", "a",
                          "ghost 1 2", "A 1 2", "a 1 2 #c", "a 1 2\na 1 2", "a 1 2\nroot 0 0 0 0 0 0"}) {
    bodies.push_back("root 0 0 0 0 0 0\n" + std::string(bad));
  }
  for (const char* bad : {"rooq 0 0 0 0 0 0", "root 0 0 0 0 0", "root 0 0 0 0 0 0 0", "root\t0 0 0 0 0 -1e999"}) {
    bodies.push_back(std::string(bad) + "\na 1 2");
  }
  for (const std::string& body : bodies) {
    const auto first = Amc("1\n" + body + "\n").diagnostics;
    const auto third = Amc("1\n" + good + "2\n" + good + "3\n" + body + "\n").diagnostics;
    ASSERT_TRUE(first.HasErrors()) << body;
    ASSERT_EQ(first.items().size(), third.items().size()) << body << "\n" << third.FormatAll();
    for (size_t i = 0; i < first.items().size(); ++i) {
      const Diagnostic& x = first.items()[i];
      const Diagnostic& y = third.items()[i];
      EXPECT_EQ(x.code, y.code) << body;
      EXPECT_EQ(x.severity, y.severity) << body;
      EXPECT_EQ(x.where.line + 6, y.where.line) << body;
      EXPECT_EQ(x.where.column, y.where.column) << body;
      EXPECT_EQ(x.message, y.message) << body;
    }
  }
  // Blanks before the bone and after its values are no error there either.
  auto r = Amc("1\n" + good + "2\n" + good + "3\nroot 0 0 0 0 0 0\n  a 7 8\t\n");
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.value->values[16 + 7], 8.0);
}

// LF, CRLF and lone CR mixed in one file each end one line (the line scanner looks for '\n' and
// then for a '\r' before it).
TEST(AmcReader, MixedLineEndingsEachEndALine) {
  const std::string text = "1\nroot 0 0 0 0 0 0\r\na 1 2\r2\r\nroot 0 0 0 0 0 0\na 3 4\n\r3\rroot 0 0 0 0 0 0\r\na 5 ";
  auto r = Amc(text + "6");
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  ASSERT_EQ(r.value->frame_count(), 3);
  EXPECT_EQ(r.value->values[8 + 7], 4.0);
  EXPECT_EQ(r.value->values[16 + 7], 6.0);
  auto bad = Amc(text + "x\r");
  ASSERT_TRUE(HasDiag(bad.diagnostics, DiagCode::kAmcBadNumber, 10, Severity::kError));
  EXPECT_EQ(bad.diagnostics.items()[0].where.column, 5u);
  EXPECT_EQ(bad.diagnostics.items()[0].where.byte_offset, text.size());
}

TEST(AmcReader, LimitsFramesWithoutAllocatingByLabel) {
  AsfAmcParseOptions tight;
  tight.limits.max_frames = 3;
  std::string text;
  for (int f = 1; f <= 5; ++f) text += std::to_string(f) + "\nroot 0 0 0 0 0 0\na 0 0\n";
  auto r = Amc(text, tight);
  EXPECT_TRUE(HasDiag(r.diagnostics, DiagCode::kLimitExceeded, 10, Severity::kError));
  // A huge label allocates nothing: one frame is one row.
  auto big = Amc("4000000000\nroot 0 0 0 0 0 0\na 0 0\n");
  ASSERT_TRUE(big.ok());
  EXPECT_EQ(big.value->values.size(), 8u);
}

TEST(AmcReader, WarnsWhenAngleUnitsDisagree) {
  std::string rad_asf = kTwoBones;
  rad_asf.insert(rad_asf.find(":root"), ":units\n  angle rad\n");
  auto asf = ParseAsf(rad_asf, "t.asf", {});
  ASSERT_TRUE(asf.ok());
  auto r = ParseAmc(":DEGREES\n1\nroot 0 0 0 0 0 0\na 90 0\n", "t.amc", *asf.value, {});
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(HasDiag(r.diagnostics, DiagCode::kAmcAngleUnits, 1, Severity::kWarning));
  // The AMC's own declaration wins: 90 degrees about x turns bone a (+y) onto +z.
  auto m = ToCanonical(*asf.value, &*r.value, FrameRate::Rational(120, 1));
  ASSERT_TRUE(m.ok());
  const auto sites = Sites(*m.value, 0);
  EXPECT_NEAR((sites[0] - Vec3(1, 0, 2)).norm(), 0.0, kHandTol) << sites[0].transpose();
}

// Hand-computed cases of the convention R = C * M * C^-1 (C from the axis, M in dof order).
// The parse for `info` and `validate` (AsfAmcParseOptions::frames = kFirst) against the whole
// parse of the same text: the same diagnostics, item for item; and when it succeeds the same
// header, tracks, line order and frame labels, with the first frame's values alone stored (bit
// for bit the whole parse's), or every frame where `first_only` is false.
void ExpectFirstFrameParseMatches(std::string_view text, const AsfDocument& asf, bool first_only,
                                  AsfAmcParseOptions options = {}) {
  options.frames = ClipFrames::kAll;
  const auto whole = ParseAmc(text, "t.amc", asf, options);
  options.frames = ClipFrames::kFirst;
  const auto first = ParseAmc(text, "t.amc", asf, options);
  EXPECT_EQ(first.diagnostics.FormatAll(), whole.diagnostics.FormatAll());
  ASSERT_EQ(first.diagnostics.items().size(), whole.diagnostics.items().size());
  for (size_t i = 0; i < whole.diagnostics.items().size(); ++i) {
    const Diagnostic& x = whole.diagnostics.items()[i];
    const Diagnostic& y = first.diagnostics.items()[i];
    EXPECT_EQ(y.where.line, x.where.line) << x.message;
    EXPECT_EQ(y.where.column, x.where.column) << x.message;
    EXPECT_EQ(y.where.byte_offset, x.where.byte_offset) << x.message;
    EXPECT_EQ(y.count, x.count) << x.message;
  }
  ASSERT_EQ(first.ok(), whole.ok());
  if (!whole.ok()) return;
  const AmcDocument& a = *whole.value;
  const AmcDocument& b = *first.value;
  EXPECT_FALSE(a.first_frame_only);
  EXPECT_EQ(b.first_frame_only, first_only);
  EXPECT_EQ(b.frame_count(), a.frame_count());
  EXPECT_EQ(b.frame_labels, a.frame_labels);
  EXPECT_EQ(b.comments, a.comments);
  EXPECT_EQ(b.fully_specified, a.fully_specified);
  EXPECT_EQ(b.angle_unit, a.angle_unit);
  EXPECT_EQ(b.line_order, a.line_order);
  EXPECT_EQ(b.values_per_frame, a.values_per_frame);
  ASSERT_EQ(b.tracks.size(), a.tracks.size());
  for (size_t t = 0; t < a.tracks.size(); ++t) {
    EXPECT_EQ(b.tracks[t].name, a.tracks[t].name);
    EXPECT_EQ(b.tracks[t].first_value, a.tracks[t].first_value);
  }
  const size_t stored = first_only ? std::min<size_t>(a.frame_labels.size(), 1) : a.frame_labels.size();
  EXPECT_EQ(b.stored_frames(), static_cast<int64_t>(stored));
  ASSERT_EQ(b.values.size(), stored * a.values_per_frame);
  EXPECT_EQ(std::memcmp(b.values.data(), a.values.data(), b.values.size() * sizeof(double)), 0);
}

// Every shared and own AMC against every ASF in its folder (those of other subjects fail with
// unknown bones: the errors must match too).
TEST(AmcReader, FirstFrameParseOfRealFilesStoresOneFrame) {
  MOCAP_REQUIRE_SHARED();
  size_t checked = 0, stored_one = 0;
  for (const std::filesystem::path& dir : {test::SharedData() / "asf_amc", test::OwnData() / "asf_amc"}) {
    for (const auto& amc_path : test::FilesWithExtension(dir, ".amc")) {
      const std::string text = test::ReadText(amc_path);
      for (const auto& asf_path : test::FilesWithExtension(amc_path.parent_path(), ".asf")) {
        SCOPED_TRACE(amc_path.string() + " with " + asf_path.string());
        const auto asf = ParseAsf(test::ReadText(asf_path), asf_path.string(), {});
        if (!asf.ok()) continue;
        bool translated = false;  // a bone with a 't' or 'l' dof: every frame stays stored
        for (const AsfBone& bone : asf.value->bones) {
          for (AsfDof d : bone.dofs) translated |= d == AsfDof::kTx || d == AsfDof::kTy || d == AsfDof::kTz || d == AsfDof::kL;
        }
        ExpectFirstFrameParseMatches(text, *asf.value, !translated);
        ++checked;
        AsfAmcParseOptions first_only;
        first_only.frames = ClipFrames::kFirst;
        const auto first = ParseAmc(text, "t.amc", *asf.value, first_only);
        if (first.ok() && first.value->frame_count() > 1 && first.value->values.size() == first.value->values_per_frame) {
          ++stored_one;
        }
      }
    }
  }
  EXPECT_GE(checked, 10u);
  EXPECT_GE(stored_one, 4u);  // the shared CMU and Endorphin AMCs with their own skeletons
}

// Errors and warnings in a late frame, read by the faster path (see LaterFramesReportLikeTheFirst)
// into the reused row, are those of the whole parse, at the same places; so are the limits.
TEST(AmcReader, FirstFrameParseReportsLateFramesLikeTheWholeParse) {
  const AsfDocument asf = TwoBones();
  const std::string good = "root 1 2 3 4 5 6\na 7 8\n";
  std::vector<std::string> late;
  for (const char* bad : {"a 1 1e400", "a 1 x", "a nan 2", "a 1 2 3", "a 1", "ghost 1 2", "a 1 2\na 1 2",
                          "b 1", "rooq 0 0 0 0 0 0\na 1 2", "root 0 0 0 0 0\na 1 2", ":DEGREES", "12.5", "-"}) {
    late.push_back("root 9 9 9 9 9 9\n" + std::string(bad) + "\n");
  }
  late.push_back("root 9 9 9 9 9 9\n");                     // a missing: held, AMC306
  late.push_back("a 3 4\n7\n" + good + "9\n" + good);        // root missing, labels skip: AMC305
  late.push_back("# a comment\n\n" + good + "4\n");          // an empty last frame
  for (const std::string& tail : late) {
    SCOPED_TRACE(tail);
    const std::string text = ":DEGREES\n1\n" + good + "2\n" + good + "3\n" + tail;
    ExpectFirstFrameParseMatches(text, asf, true);
    AsfAmcParseOptions strict;
    strict.strict = true;
    ExpectFirstFrameParseMatches(text, asf, true, strict);
    AsfAmcParseOptions tight;
    tight.limits.max_frames = 2;
    ExpectFirstFrameParseMatches(text, asf, true, tight);
  }
  // The stored frame is written alone.
  AsfAmcParseOptions first_only;
  first_only.frames = ClipFrames::kFirst;
  const auto first = Amc("1\n" + good + "2\n" + good, first_only);
  ASSERT_TRUE(first.ok()) << first.diagnostics.FormatAll();
  EXPECT_EQ(WriteAmc(*first.value), "1\nroot 1 2 3 4 5 6\na 7 8\n");
}

// Against a skeleton with a bone translation every frame is stored: the canonical clip of a
// later frame alone may overflow (FirstFrameConversionWithBoneTranslationsIsWhole).
TEST(AmcReader, FirstFrameParseStoresEveryFrameAgainstBoneTranslations) {
  const std::string asf_text =
      ":bonedata\n  begin\n    name s\n    direction 0 1 0\n    length 1\n    axis 0 0 90 XYZ\n    dof tx l\n  end\n"
      ":hierarchy\n  begin\n    root s\n  end\n";
  const auto asf = ParseAsf(asf_text, "t.asf", {});
  ASSERT_TRUE(asf.ok()) << asf.diagnostics.FormatAll();
  ExpectFirstFrameParseMatches("1\nroot 0 0 0 0 0 0\ns 2 0.5\n2\nroot 0 0 0 0 0 0\ns 1.7e308 0.5\n", *asf.value, false);
}

// The same through LoadAsfAmcFile (info, validate) for files with a problem in a late frame.
TEST(AsfAmcIo, FirstFrameLoadReportsLateFramesLikeTheWholeLoad) {
  const test::TempDirGuard dir("amc_first_frame");
  std::ofstream(dir.path / "t.asf") << kTwoBones;
  const std::string good = "root 1 2 3 4 5 6\na 7 8\n";
  for (const std::string& tail : std::vector<std::string>{"root 0 0 0 0 0 0\n", "root 0 0 0 0 0 0\na 1 x\n", "7\n" + good}) {
    SCOPED_TRACE(tail);
    std::ofstream(dir.path / "t.amc", std::ios::binary) << "1\n" + good + "2\n" + good + "3\n" + tail;
    LoadOptions options;
    options.skeleton_path = (dir.path / "t.asf").string();
    const ParseResult<LoadedMotion> whole = LoadAsfAmcFile((dir.path / "t.amc").string(), options);
    options.clip_frames = ClipFrames::kFirst;
    const ParseResult<LoadedMotion> first = LoadAsfAmcFile((dir.path / "t.amc").string(), options);
    EXPECT_FALSE(whole.diagnostics.empty());
    test::ExpectFirstFrameLoadMatches(whole, first);
  }
}

TEST(AsfCanonical, AxisFrameRotatesAboutTheRotatedAxis) {
  const std::string asf =
      ":root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n:bonedata\n  begin\n    name b\n    direction 1 0 0\n"
      "    length 2\n    axis 0 0 90 XYZ\n    dof rx\n  end\n:hierarchy\n  begin\n    root b\n  end\n";
  // C = Rz(90): rx turns about C*x = +y; 90 degrees about +y takes (2,0,0) to (0,0,-2).
  const Motion m = Canonical(asf, "1\nroot 0 0 0 0 0 0\nb 90\n");
  EXPECT_NEAR((Sites(m, 0)[0] - Vec3(0, 0, -2)).norm(), 0.0, kHandTol) << Sites(m, 0)[0].transpose();
  EXPECT_EQ(m.skeleton.end_sites[0].name, "b");
}

TEST(AsfCanonical, DofOrderIsApplicationOrder) {
  const std::string asf = std::string(
      ":bonedata\n  begin\n    name b\n    direction 0 1 0\n    length 1\n    axis 0 0 0 XYZ\n    dof ORDER\n  end\n"
      ":hierarchy\n  begin\n    root b\n  end\n");
  auto with = [&](const std::string& order) {
    std::string s = asf;
    s.replace(s.find("ORDER"), 5, order);
    return s;
  };
  // rx rz: M = Rz * Rx: Rx(90) takes +y to +z, Rz keeps +z.
  const Motion xz = Canonical(with("rx rz"), "1\nroot 0 0 0 0 0 0\nb 90 90\n");
  EXPECT_NEAR((Sites(xz, 0)[0] - Vec3(0, 0, 1)).norm(), 0.0, kHandTol);
  // rz rx: M = Rx * Rz: Rz(90) takes +y to -x, Rx keeps -x.
  const Motion zx = Canonical(with("rz rx"), "1\nroot 0 0 0 0 0 0\nb 90 90\n");
  EXPECT_NEAR((Sites(zx, 0)[0] - Vec3(-1, 0, 0)).norm(), 0.0, kHandTol);
}

TEST(AsfCanonical, RootFollowsOrderAxisAndOrientation) {
  const std::string asf =
      ":root\n  order RY TZ RX TX RZ TY\n  axis XYZ\n  position 0 0 0\n  orientation 0 0 90\n:bonedata\n  begin\n"
      "    name b\n    direction 1 0 0\n    length 1\n    axis 0 0 0 XYZ\n  end\n:hierarchy\n  begin\n    root b\n  end\n";
  // Values: RY=0 TZ=3 RX=90 TX=1 RZ=0 TY=2. C = Rz(90): RX turns about +y; (1,0,0) -> (0,0,-1).
  const Motion m = Canonical(asf, "1\nroot 0 3 90 1 0 2\n");
  std::vector<Vec3> joints, sites;
  FramePositions(m.skeleton, m.clip, 0, joints, sites);
  EXPECT_NEAR((joints[0] - Vec3(1, 2, 3)).norm(), 0.0, kHandTol);
  EXPECT_NEAR((sites[0] - Vec3(1, 2, 2)).norm(), 0.0, kHandTol) << sites[0].transpose();
  // The rotation channels compose in the order listed: RY, RX, RZ -> M = Rz * Rx * Ry (kYXZ).
  const std::string plain =
      ":root\n  order RY TZ RX TX RZ TY\n  axis XYZ\n:bonedata\n:hierarchy\n  begin\n  end\n";
  const Motion p = Canonical(plain, "1\nroot 20 0 30 0 40 0\n");
  const Quat expected = QuatFromEuler(Vec3(30, 20, 40) * kDegToRad, EulerOrder::kYXZ);
  EXPECT_TRUE(test::QuatNear(p.clip.rotations[0], expected, 1e-12));
  const Quat other = QuatFromEuler(Vec3(30, 20, 40) * kDegToRad, EulerOrder::kXYZ);
  EXPECT_FALSE(test::QuatNear(p.clip.rotations[0], other, 1e-3));
}

TEST(AsfCanonical, TranslationAndLengthDofs) {
  const std::string asf =
      ":bonedata\n  begin\n    name s\n    direction 0 1 0\n    length 1\n    axis 0 0 90 XYZ\n    dof tx l\n  end\n"
      "  begin\n    name t\n    direction 1 0 0\n    length 1\n    axis 0 0 0 XYZ\n  end\n"
      ":hierarchy\n  begin\n    root s\n    s t\n  end\n";
  // tx = 2 in the bone's axis frame (C = Rz(90)) moves the start by (0,2,0); l = 0.5 makes s 1.5 long.
  const Motion m = Canonical(asf, "1\nroot 0 0 0 0 0 0\ns 2 0.5\n");
  std::vector<Vec3> joints, sites;
  FramePositions(m.skeleton, m.clip, 0, joints, sites);
  EXPECT_NEAR((joints[1] - Vec3(0, 2, 0)).norm(), 0.0, kHandTol) << joints[1].transpose();
  EXPECT_NEAR((joints[2] - Vec3(0, 3.5, 0)).norm(), 0.0, kHandTol) << joints[2].transpose();
  EXPECT_NEAR((sites[0] - Vec3(1, 3.5, 0)).norm(), 0.0, kHandTol);
  EXPECT_TRUE(m.clip.translation_animated[1] && m.clip.translation_animated[2]);
}

TEST(AsfCanonical, RadiansEqualDegrees) {
  const std::string rad_asf = test::ReadText(test::OwnData() / "asf_amc" / "unusual_root.asf");
  const std::string rad_amc = test::ReadText(test::OwnData() / "asf_amc" / "unusual_root.amc");
  const Motion r = Canonical(rad_asf, rad_amc);
  // The same file in degrees: every angle (axis, orientation, rotation values) times 180/pi.
  auto deg = [](double rad) { return std::to_string(rad * kRadToDeg); };
  std::string asf_deg = rad_asf;
  asf_deg.replace(asf_deg.find("angle rad"), 9, "angle deg");
  asf_deg.replace(asf_deg.find("orientation 0.1 -0.2 0.3"), 24, "orientation " + deg(0.1) + " " + deg(-0.2) + " " + deg(0.3));
  asf_deg.replace(asf_deg.find("axis 0.2 0.4 -0.6 YZX"), 21, "axis " + deg(0.2) + " " + deg(0.4) + " " + deg(-0.6) + " YZX");
  asf_deg.replace(asf_deg.find("axis 0.5 0 0 XYZ"), 16, "axis " + deg(0.5) + " 0 0 XYZ");
  const std::string amc_deg =
      ":DEGREES\n1\nroot " + deg(0.3) + " 1.5 " + deg(-0.2) + " 2.5 -3.5 " + deg(0.7) + "\nleg " + deg(0.4) + " " + deg(-0.5) +
      "\nslider 0.1 -0.2 0.3 " + deg(0.6) + " 0.25\ntoe " + deg(0.8) + "\n2\nroot " + deg(-0.1) + " 1.6 " + deg(0.25) +
      " 2.4 -3.4 " + deg(-0.6) + "\nleg " + deg(-0.3) + " " + deg(0.45) + "\nslider 0.15 -0.25 0.05 " + deg(-0.7) +
      " 0.5\ntoe " + deg(-0.2) + "\n";
  const Motion d = Canonical(asf_deg, amc_deg);
  for (int64_t f = 0; f < 2; ++f) {
    std::vector<Vec3> rj, rs, dj, ds;
    FramePositions(r.skeleton, r.clip, f, rj, rs);
    FramePositions(d.skeleton, d.clip, f, dj, ds);
    ASSERT_EQ(rj.size(), dj.size());
    // std::to_string keeps 6 decimals of a degree: ~1e-8 rad, times lengths of a few units.
    for (size_t j = 0; j < rj.size(); ++j) EXPECT_NEAR((rj[j] - dj[j]).norm(), 0.0, 1e-6);
    for (size_t s = 0; s < rs.size(); ++s) EXPECT_NEAR((rs[s] - ds[s]).norm(), 0.0, 1e-6);
  }
  // And radians are not read as degrees: root = C * M * C^-1 with C = ZXY(0.1, -0.2, 0.3) and
  // M from RZ=0.3, RX=-0.2, RY=0.7 applied in that order (kZXY); translation (TX, TY, TZ).
  std::vector<Vec3> j0, s0;
  FramePositions(r.skeleton, r.clip, 0, j0, s0);
  EXPECT_NEAR((j0[0] - Vec3(1.5, 2.5, -3.5)).norm(), 0.0, kHandTol);
  const Quat c = QuatFromEuler(Vec3(0.1, -0.2, 0.3), EulerOrder::kZXY);
  const Quat expected = c * QuatFromEuler(Vec3(-0.2, 0.7, 0.3), EulerOrder::kZXY) * c.conjugate();
  EXPECT_TRUE(test::QuatNear(r.clip.rotations[0], expected, 1e-12));
}

TEST(AsfCanonical, RestPoseIsOneFrame) {
  auto asf = ParseAsf(test::ReadText(test::OwnData() / "asf_amc" / "out_of_order_hierarchy.asf"), "o.asf", {});
  ASSERT_TRUE(asf.ok());
  auto m = ToCanonical(*asf.value, nullptr, FrameRate::Rational(120, 1));
  ASSERT_TRUE(m.ok()) << m.diagnostics.FormatAll();
  EXPECT_EQ(m.value->clip.frame_count, 1);
  EXPECT_EQ(m.value->skeleton.names,
            (std::vector<std::string>{"root", "upperarm", "forearm", "hand", "leg"}));
  std::vector<Vec3> joints, sites;
  FramePositions(m.value->skeleton, m.value->clip, 0, joints, sites);
  EXPECT_NEAR((joints[3] - Vec3(2, 3, 0)).norm(), 0.0, kHandTol);  // hand starts at forearm's end
  ASSERT_EQ(sites.size(), 2u);
}

// ClipFrames::kFirst converts row 0 alone where no later row can fail the clip's checks: a
// skeleton without bone translations; the clip's row 0 is the whole conversion's.
TEST(AsfCanonical, FirstFrameConversionOfRotationsOnlyIsOneRow) {
  const AsfDocument asf = TwoBones();
  const auto amc = Amc("1\nroot 1 2 3 10 20 30\na 40 50\n2\nroot 4 5 6 -10 -20 -30\na -40 1e300\n");
  ASSERT_TRUE(amc.ok()) << amc.diagnostics.FormatAll();
  const auto whole = ToCanonical(asf, &*amc.value, FrameRate::Rational(120, 1), "t.amc");
  const auto first = ToCanonical(asf, &*amc.value, FrameRate::Rational(120, 1), "t.amc", ClipFrames::kFirst);
  ASSERT_TRUE(whole.ok() && first.ok()) << whole.diagnostics.FormatAll() << first.diagnostics.FormatAll();
  EXPECT_EQ(first.diagnostics.FormatAll(), whole.diagnostics.FormatAll());
  const Clip& a = whole.value->clip;
  const Clip& b = first.value->clip;
  EXPECT_EQ(a.frame_count, 2);
  EXPECT_EQ(b.frame_count, 1);
  EXPECT_EQ(b.rotations.size(), 3u);
  for (int32_t j = 0; j < 3; ++j) {
    EXPECT_EQ(b.rotations[b.index(0, j)].coeffs(), a.rotations[a.index(0, j)].coeffs()) << j;
    EXPECT_EQ(b.translation(0, j), a.translation(0, j)) << j;
  }
}

// A bone translation ('t' or 'l' dof) can overflow in a later row alone: kFirst then converts
// every row, and reports what the whole conversion reports.
TEST(AsfCanonical, FirstFrameConversionWithBoneTranslationsIsWhole) {
  const std::string asf_text =
      ":bonedata\n  begin\n    name s\n    direction 0 1 0\n    length 1\n    axis 0 0 90 XYZ\n    dof tx l\n  end\n"
      ":hierarchy\n  begin\n    root s\n  end\n";
  const auto asf = ParseAsf(asf_text, "t.asf", {});
  ASSERT_TRUE(asf.ok()) << asf.diagnostics.FormatAll();
  const auto convert = [&](const std::string& amc_text, ClipFrames frames) {
    const auto amc = ParseAmc(amc_text, "t.amc", *asf.value, {});
    EXPECT_TRUE(amc.ok()) << amc.diagnostics.FormatAll();
    return ToCanonical(*asf.value, &*amc.value, FrameRate::Rational(120, 1), "t.amc", frames);
  };
  const std::string overflow_later = "1\nroot 0 0 0 0 0 0\ns 2 0.5\n2\nroot 0 0 0 0 0 0\ns 1.7e308 0.5\n";
  const auto whole = convert(overflow_later, ClipFrames::kAll);
  const auto first = convert(overflow_later, ClipFrames::kFirst);
  EXPECT_FALSE(whole.ok());
  EXPECT_NE(whole.diagnostics.FormatAll().find("clip has non-finite values"), std::string::npos)
      << whole.diagnostics.FormatAll();
  EXPECT_FALSE(first.ok());
  EXPECT_EQ(first.diagnostics.FormatAll(), whole.diagnostics.FormatAll());
  const auto finite = convert("1\nroot 0 0 0 0 0 0\ns 2 0.5\n2\nroot 0 0 0 0 0 0\ns 3 0.5\n", ClipFrames::kFirst);
  ASSERT_TRUE(finite.ok()) << finite.diagnostics.FormatAll();
  EXPECT_EQ(finite.value->clip.frame_count, 2);
}

// A document built in code may hold a non-finite value (ParseAmc rejects them): kFirst then
// converts every row, so that the clip's checks still find it.
TEST(AsfCanonical, FirstFrameConversionOfANonFiniteDocumentIsWhole) {
  const AsfDocument asf = TwoBones();
  auto amc = Amc("1\nroot 1 2 3 10 20 30\na 40 50\n2\nroot 4 5 6 -10 -20 -30\na -40 60\n");
  ASSERT_TRUE(amc.ok()) << amc.diagnostics.FormatAll();
  amc.value->values[amc.value->values_per_frame + 6] = std::numeric_limits<double>::quiet_NaN();  // row 1, a rx
  const auto whole = ToCanonical(asf, &*amc.value, FrameRate::Rational(120, 1), "t.amc");
  const auto first = ToCanonical(asf, &*amc.value, FrameRate::Rational(120, 1), "t.amc", ClipFrames::kFirst);
  EXPECT_FALSE(whole.ok());
  EXPECT_FALSE(first.ok());
  EXPECT_NE(first.diagnostics.FormatAll().find("clip has non-finite values"), std::string::npos)
      << first.diagnostics.FormatAll();
  EXPECT_EQ(first.diagnostics.FormatAll(), whole.diagnostics.FormatAll());
}

// ClipFrames::kFirst (info, validate) through LoadAsfAmcFile: the whole load's skeleton,
// diagnostics, timing and first frame, bit for bit, with the file's frame count and duration,
// for every shared and own AMC and ASF.
TEST(AsfAmcIo, FirstFrameLoadMatchesTheWholeLoad) {
  MOCAP_REQUIRE_SHARED();
  std::vector<std::filesystem::path> files;
  for (const std::filesystem::path& dir : {test::SharedData() / "asf_amc", test::OwnData() / "asf_amc"}) {
    for (const char* ext : {".amc", ".asf"}) {
      for (const auto& p : test::FilesWithExtension(dir, ext)) files.push_back(p);
    }
  }
  ASSERT_GE(files.size(), 10u);
  size_t fewer = 0;  // loads whose clip holds fewer frames than the file
  for (const std::filesystem::path& path : files) {
    SCOPED_TRACE(path.string());
    const ParseResult<LoadedMotion> whole = LoadAsfAmcFile(path.string(), {});
    LoadOptions first_only;
    first_only.clip_frames = ClipFrames::kFirst;
    const ParseResult<LoadedMotion> first = LoadAsfAmcFile(path.string(), first_only);
    test::ExpectFirstFrameLoadMatches(whole, first);
    if (!whole.ok() || !first.ok()) continue;
    EXPECT_EQ(first.value->source.units, whole.value->source.units);
    EXPECT_EQ(first.value->source.channels, whole.value->source.channels);
    const int64_t kept = first.value->motion.clip.frame_count;
    if (kept < whole.value->motion.clip.frame_count) ++fewer;
    ASSERT_GE(kept, 1);
  }
  EXPECT_GE(fewer, 4u);  // the shared CMU and Endorphin AMCs animate rotations only
}


// Frames are converted in ranges on every core, each key written once (the rest pose first for a
// joint no dof drives). 1500 frames of TwoBones (bone b has no dofs): every frame as computed on
// its own, b at rest throughout.
TEST(AsfCanonical, EveryFrameOfALongMotionIsItsOwnKeys) {
  std::string text = ":FULLY-SPECIFIED\n:DEGREES\n";
  for (int f = 1; f <= 1500; ++f) {
    text += std::to_string(f) + "\nroot " + std::to_string(0.01 * f) + " 1 2 " + std::to_string(f % 90) + " 0 " +
            std::to_string(-0.5 * (f % 40)) + "\na " + std::to_string(f % 77) + " " + std::to_string(0.25 * (f % 13)) + "\n";
  }
  const Motion m = Canonical(kTwoBones, text);
  ASSERT_EQ(m.clip.frame_count, 1500);
  for (int64_t f : {int64_t{0}, int64_t{511}, int64_t{512}, int64_t{1023}, int64_t{1499}}) {
    SCOPED_TRACE(f);
    std::string one = ":FULLY-SPECIFIED\n:DEGREES\n1\n";
    const size_t at = text.find("\n" + std::to_string(f + 1) + "\nroot");
    const size_t end = text.find("\n" + std::to_string(f + 2) + "\nroot");
    one += text.substr(at + 2 + std::to_string(f + 1).size(), end == std::string::npos ? std::string::npos : end - at - 1 - std::to_string(f + 1).size());
    const Motion single = Canonical(kTwoBones, one);
    ASSERT_EQ(single.clip.frame_count, 1);
    for (int32_t j = 0; j < m.clip.joint_count; ++j) {
      EXPECT_EQ(m.clip.rotations[m.clip.index(f, j)].coeffs(), single.clip.rotations[single.clip.index(0, j)].coeffs()) << j;
      EXPECT_EQ(m.clip.translation(f, j), single.clip.translation(0, j)) << j;
    }
  }
  const int32_t b = 2;  // root, a, b
  EXPECT_EQ(m.clip.translation_track, (std::vector<int32_t>{0, -1, -1}));  // the root's alone is animated
  for (int64_t f = 0; f < m.clip.frame_count; ++f) {
    ASSERT_EQ(m.clip.rotations[m.clip.index(f, b)].coeffs(), m.skeleton.rest_local[b].rotation.coeffs()) << f;
    ASSERT_EQ(m.clip.translation(f, b), m.skeleton.rest_local[b].translation) << f;
  }
}

// ToCanonical of an rvalue document gives its values back as it converts them: the same clip,
// bit for bit, and the document's values empty after (its labels kept). CMU 01_01, 2751 frames.
TEST(AsfCanonical, ConsumingTheValuesGivesTheSameClip) {
  auto asf = ParseAsf(test::ReadText(test::SharedData() / "asf_amc" / "cmu" / "01.asf"), "01.asf", {});
  ASSERT_TRUE(asf.ok()) << asf.diagnostics.FormatAll();
  auto amc = ParseAmc(test::ReadText(test::SharedData() / "asf_amc" / "cmu" / "01_01.amc"), "01_01.amc", *asf.value, {});
  ASSERT_TRUE(amc.ok()) << amc.diagnostics.FormatAll();
  const auto kept = ToCanonical(*asf.value, &*amc.value, FrameRate::Rational(120, 1), "01_01.amc");
  ASSERT_TRUE(kept.ok()) << kept.diagnostics.FormatAll();
  const int64_t frames = amc.value->frame_count();
  const auto consumed = ToCanonical(*asf.value, std::move(*amc.value), FrameRate::Rational(120, 1), "01_01.amc");
  ASSERT_TRUE(consumed.ok()) << consumed.diagnostics.FormatAll();
  EXPECT_EQ(consumed.diagnostics.FormatAll(), kept.diagnostics.FormatAll());
  EXPECT_TRUE(amc.value->values.empty());  // NOLINT(bugprone-use-after-move): the values alone are taken
  EXPECT_EQ(amc.value->frame_count(), frames);
  const Clip& a = kept.value->clip;
  const Clip& b = consumed.value->clip;
  ASSERT_EQ(a.rotations.size(), b.rotations.size());
  ASSERT_EQ(a.frame_count, 2751);
  EXPECT_EQ(std::memcmp(a.rotations.data(), b.rotations.data(), a.rotations.size() * sizeof(Quat)), 0);
  ASSERT_EQ(a.translation_track, b.translation_track);
  ASSERT_EQ(a.translation_keys.size(), b.translation_keys.size());
  EXPECT_EQ(std::memcmp(a.translation_keys.data(), b.translation_keys.data(), a.translation_keys.size() * sizeof(Vec3)), 0);
  EXPECT_EQ(a.translation_animated, b.translation_animated);
}

}  // namespace
}  // namespace mocap::formats

namespace mocap::formats {
namespace {

// ParseAmc tells the text it is through with (AsfAmcParseOptions::text_read) and never reads it
// again: with that text overwritten as it is told, the document and the diagnostics (a late
// error's line included) are those of a parse without the hook.
TEST(AmcReader, TextToldAsReadIsNotReadAgain) {
  std::string clean = ":FULLY-SPECIFIED\n:DEGREES\n";
  constexpr int kFrames = 120000;  // about 6 MB: two 2 MiB parts told, and more
  for (int f = 1; f <= kFrames; ++f) {
    clean += std::to_string(f) + "\nroot " + std::to_string(0.01 * f) + " 1 2 " + std::to_string(f % 90) + " 0 3.5\na " +
             std::to_string(f % 77) + " " + std::to_string(0.25 * (f % 13)) + "\n";
  }
  const std::string late_error = clean + std::to_string(kFrames + 1) + "\nroot 1 2 3 4 5 6\na 1 x\n";
  for (const std::string* text : {static_cast<const std::string*>(&clean), static_cast<const std::string*>(&late_error)}) {
    const auto plain = Amc(*text);
    std::string scratch = *text;
    size_t told = 0, told_end = 0;
    AsfAmcParseOptions options;
    options.text_read = [&](size_t begin, size_t end) {
      EXPECT_EQ(begin, told_end);  // in order, without gaps
      std::memset(scratch.data() + begin, '#', end - begin);
      told += end - begin;
      told_end = end;
    };
    const auto hooked = Amc(scratch, options);
    // Up to the last 2 MiB boundary passed (TextTrail): the last lines start between 4 and 6 MiB.
    ASSERT_GT(text->size(), size_t{4} << 20);
    ASSERT_LT(text->size(), size_t{6} << 20);
    EXPECT_EQ(told, size_t{4} << 20);
    EXPECT_EQ(hooked.diagnostics.FormatAll(), plain.diagnostics.FormatAll());
    ASSERT_EQ(hooked.ok(), plain.ok());
    if (!plain.ok()) continue;
    EXPECT_EQ(hooked.value->values, plain.value->values);
    EXPECT_EQ(hooked.value->frame_labels, plain.value->frame_labels);
  }
  EXPECT_FALSE(Amc(late_error).ok());
}

}  // namespace
}  // namespace mocap::formats
