// SPDX-License-Identifier: MIT
// ASF reader: fixtures (lower case, axis before order, unusual root, dof subsets, limits) and
// hostile input with exact codes and lines.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "acclaim_test_util.h"
#include "mocap/formats/asf_amc.h"
#include "test_data.h"

namespace mocap::formats {
namespace {

ParseResult<AsfDocument> Parse(const std::string& text, AsfAmcParseOptions options = {}) {
  return ParseAsf(text, "t.asf", options);
}

// The first diagnostic with `code`, or null.
const Diagnostic* Find(const Diagnostics& d, DiagCode code) {
  for (const Diagnostic& x : d.items()) {
    if (x.code == code) return &x;
  }
  return nullptr;
}

using test_util::HasDiag;

// True when parsing `text` reports `code` of `severity` on `line`.
::testing::AssertionResult AsfReports(const std::string& text, DiagCode code, uint32_t line, Severity severity) {
  return HasDiag(Parse(text).diagnostics, code, line, severity);
}

// A small valid skeleton; `bones` and `hierarchy` are inserted verbatim.
std::string Skeleton(const std::string& bones, const std::string& hierarchy) {
  return ":version 1.10\n:name t\n:units\n  angle deg\n:root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n"
         "  position 0 0 0\n  orientation 0 0 0\n:bonedata\n" +  // lines 1-10
         bones + ":hierarchy\n  begin\n" + hierarchy + "  end\n";
}

std::string Bone(const std::string& name, const std::string& extra = "") {
  return "  begin\n    name " + name + "\n    direction 1 0 0\n    length 1\n    axis 0 0 0 XYZ\n" + extra + "  end\n";
}

TEST(AsfReader, ReadsLowerCaseAxisFirstFixture) {
  const auto path = test::OwnData() / "asf_amc" / "lower_case_axis_first.asf";
  auto r = ParseAsf(test::ReadText(path), path.string(), {});
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  const AsfDocument& d = *r.value;
  EXPECT_EQ(d.version, "1.10");
  EXPECT_EQ(d.name, "lowercase");
  ASSERT_TRUE(d.units.length && d.units.mass && d.units.angle);
  EXPECT_EQ(*d.units.length, 0.01);
  EXPECT_EQ(*d.units.angle, AngleUnit::kDegrees);
  ASSERT_EQ(d.units.other.size(), 1u);
  EXPECT_EQ(d.units.other[0].first, "time");
  EXPECT_EQ(d.units.other[0].second, "1/120");
  EXPECT_TRUE(HasDiag(r.diagnostics, DiagCode::kAsfBadUnits, 8, Severity::kWarning));
  EXPECT_EQ(d.root.axis, EulerOrder::kXYZ);
  ASSERT_EQ(d.root.order.size(), 6u);
  EXPECT_EQ(d.root.order[3], AsfDof::kRx);
  ASSERT_EQ(d.bones.size(), 2u);
  EXPECT_EQ(d.bones[0].name, "spine");
  EXPECT_EQ(d.bones[0].axis[0], -90.0);
  EXPECT_EQ(d.bones[0].axis[2], 90.0);
  ASSERT_EQ(d.bones[0].limits.size(), 3u);
  EXPECT_TRUE(std::isinf(d.bones[0].limits[0].min) && d.bones[0].limits[0].min < 0);
  EXPECT_TRUE(std::isinf(d.bones[0].limits[2].max) && d.bones[0].limits[2].max > 0);
  EXPECT_EQ(d.bones[1].dofs, (std::vector<AsfDof>{AsfDof::kRz, AsfDof::kRx}));
  EXPECT_EQ(d.bones[1].limits[1].min, -45.0);
  EXPECT_EQ(d.bones[1].parent, 0);
  EXPECT_EQ(d.bones[0].parent, -1);
  // Lower-case axis orders are read, with a warning naming the line.
  EXPECT_TRUE(HasDiag(r.diagnostics, DiagCode::kAsfBadAxis, 12, Severity::kWarning));
}

TEST(AsfReader, ReadsUnusualRootAndDofSubsets) {
  const auto path = test::OwnData() / "asf_amc" / "unusual_root.asf";
  auto r = ParseAsf(test::ReadText(path), path.string(), {});
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  const AsfDocument& d = *r.value;
  EXPECT_EQ(d.units.angle_unit(), AngleUnit::kRadians);
  EXPECT_EQ(d.root.order, (std::vector<AsfDof>{AsfDof::kRz, AsfDof::kTx, AsfDof::kRx, AsfDof::kTy, AsfDof::kTz, AsfDof::kRy}));
  EXPECT_EQ(d.root.axis, EulerOrder::kZXY);
  EXPECT_EQ(d.root.position[2], 3.0);
  EXPECT_EQ(d.root.orientation[1], -0.2);
  const AsfBone& slider = d.bones[2];
  EXPECT_EQ(slider.dofs, (std::vector<AsfDof>{AsfDof::kTx, AsfDof::kTy, AsfDof::kTz, AsfDof::kRy, AsfDof::kL}));
  ASSERT_EQ(slider.limits.size(), 5u);
  EXPECT_EQ(slider.limits[4].max, 2.0);
  ASSERT_TRUE(slider.bodymass && slider.cofmass);
  EXPECT_EQ(*slider.bodymass, 3.5);
  EXPECT_EQ(d.bones[1].axis_order, EulerOrder::kYZX);
  EXPECT_EQ(d.bones[0].length, 0.0);
}

TEST(AsfReader, ReordersBonesListedBeforeTheirParents) {
  const auto path = test::OwnData() / "asf_amc" / "out_of_order_hierarchy.asf";
  auto r = ParseAsf(test::ReadText(path), path.string(), {});
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  const AsfDocument& d = *r.value;
  // :bonedata order hand, forearm, upperarm, leg -> parents first: upperarm, forearm, hand, leg.
  std::vector<std::string> order;
  for (int32_t b : d.canonical_order) order.push_back(d.bones[static_cast<size_t>(b)].name);
  EXPECT_EQ(order, (std::vector<std::string>{"upperarm", "forearm", "hand", "leg"}));
  EXPECT_EQ(d.bones[0].parent, 1);
  EXPECT_EQ(d.bones[1].parent, 2);
  EXPECT_EQ(d.bones[3].parent, -1);
}

TEST(AsfReader, AcceptsCrlfCrTabsAndBom) {
  const std::string base = Skeleton(Bone("a", "    dof rx ry\n"), "    root a\n");
  auto plain = Parse(base);
  ASSERT_TRUE(plain.ok()) << plain.diagnostics.FormatAll();
  std::string crlf, cr, tabs;
  for (char c : base) {
    crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
    cr += c == '\n' ? '\r' : c;
    tabs += c == ' ' ? '\t' : c;
  }
  for (const std::string& variant : {crlf, cr, tabs, "\xEF\xBB\xBF" + base}) {
    auto r = Parse(variant);
    ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
    EXPECT_EQ(WriteAsf(*r.value), WriteAsf(*plain.value));
  }
}

TEST(AsfReader, RejectsUnknownParentAndChild) {
  auto r = Parse(Skeleton(Bone("a"), "    root a\n    ghost a\n"));
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(HasDiag(r.diagnostics, DiagCode::kAsfUnknownBone, 20, Severity::kError));
  auto c = Parse(Skeleton(Bone("a"), "    root a ghost\n"));
  ASSERT_NE(Find(c.diagnostics, DiagCode::kAsfUnknownBone), nullptr);
  EXPECT_EQ(Find(c.diagnostics, DiagCode::kAsfUnknownBone)->where.line, 19u);
  EXPECT_EQ(Find(c.diagnostics, DiagCode::kAsfUnknownBone)->where.column, 12u);
}

TEST(AsfReader, RejectsCycles) {
  auto two = Parse(Skeleton(Bone("a") + Bone("b"), "    a b\n    b a\n"));
  EXPECT_FALSE(two.ok());
  EXPECT_NE(Find(two.diagnostics, DiagCode::kAsfHierarchyCycle), nullptr) << two.diagnostics.FormatAll();
  auto self = Parse(Skeleton(Bone("a"), "    root a\n    a a\n"));
  EXPECT_TRUE(HasDiag(self.diagnostics, DiagCode::kAsfHierarchyCycle, 20, Severity::kError));
  // A cycle through 5000 bones, detected without recursion.
  std::string bones, hier;
  const int n = 5000;
  for (int i = 0; i < n; ++i) {
    bones += Bone("b" + std::to_string(i));
    hier += "    b" + std::to_string(i) + " b" + std::to_string((i + 1) % n) + "\n";
  }
  auto longc = Parse(Skeleton(bones, hier));
  EXPECT_FALSE(longc.ok());
  EXPECT_NE(Find(longc.diagnostics, DiagCode::kAsfHierarchyCycle), nullptr);
  auto root_child = Parse(Skeleton(Bone("a"), "    root a\n    a root\n"));
  EXPECT_TRUE(HasDiag(root_child.diagnostics, DiagCode::kAsfHierarchyCycle, 20, Severity::kError));
}

TEST(AsfReader, RejectsSecondParent) {
  auto r = Parse(Skeleton(Bone("a") + Bone("b") + Bone("c"), "    root a b\n    a c\n    b c\n"));
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(HasDiag(r.diagnostics, DiagCode::kAsfMultipleParents, 33, Severity::kError));
}

TEST(AsfReader, RejectsDuplicateNamesAndReservedRoot) {
  auto dup = Parse(Skeleton(Bone("a") + Bone("a"), "    root a\n"));
  EXPECT_TRUE(HasDiag(dup.diagnostics, DiagCode::kAsfDuplicateBone, 17, Severity::kError));
  auto root = Parse(Skeleton(Bone("root"), "    root\n"));
  EXPECT_TRUE(HasDiag(root.diagnostics, DiagCode::kAsfDuplicateBone, 11, Severity::kError));
  auto ids = Parse(Skeleton(Bone("a", "    id 1\n") + Bone("b", "    id 1\n"), "    root a b\n"));
  EXPECT_TRUE(ids.ok());
  EXPECT_TRUE(HasDiag(ids.diagnostics, DiagCode::kAsfDuplicateBone, 18, Severity::kWarning));
}

TEST(AsfReader, RejectsBadDofs) {
  auto unknown = Parse(Skeleton(Bone("a", "    dof rx rw\n"), "    root a\n"));
  EXPECT_TRUE(HasDiag(unknown.diagnostics, DiagCode::kAsfBadDof, 16, Severity::kError));
  EXPECT_EQ(Find(unknown.diagnostics, DiagCode::kAsfBadDof)->where.column, 12u);
  auto repeated = Parse(Skeleton(Bone("a", "    dof rx RX\n"), "    root a\n"));
  EXPECT_TRUE(HasDiag(repeated.diagnostics, DiagCode::kAsfBadDof, 16, Severity::kError));
  EXPECT_TRUE(AsfReports(":root\n  order TX TY TX\n:bonedata\n:hierarchy\n  begin\n  end\n",
                         DiagCode::kAsfBadDof, 2, Severity::kError));
  auto empty = Parse(Skeleton(Bone("a", "    dof\n"), "    root a\n"));
  EXPECT_TRUE(empty.ok());
  EXPECT_TRUE(HasDiag(empty.diagnostics, DiagCode::kAsfBadDof, 16, Severity::kWarning));
}

TEST(AsfReader, ReportsLimitProblems) {
  auto few = Parse(Skeleton(Bone("a", "    dof rx ry\n    limits (-10 10)\n"), "    root a\n"));
  EXPECT_TRUE(few.ok());
  EXPECT_TRUE(HasDiag(few.diagnostics, DiagCode::kAsfBadLimits, 17, Severity::kWarning));
  auto inverted = Parse(Skeleton(Bone("a", "    dof rx\n    limits (10 -10)\n"), "    root a\n"));
  EXPECT_TRUE(HasDiag(inverted.diagnostics, DiagCode::kAsfBadLimits, 17, Severity::kWarning));
  auto junk = Parse(Skeleton(Bone("a", "    dof rx\n    limits (ten 10)\n"), "    root a\n"));
  EXPECT_TRUE(HasDiag(junk.diagnostics, DiagCode::kAsfBadNumber, 17, Severity::kError));
  auto split = Parse(Skeleton(Bone("a", "    dof rx ry\n    limits (-1 1)\n    (-2\n     2)\n"), "    root a\n"));
  ASSERT_TRUE(split.ok()) << split.diagnostics.FormatAll();
  ASSERT_EQ(split.value->bones[0].limits.size(), 2u);
  EXPECT_EQ(split.value->bones[0].limits[1].max, 2.0);
}

TEST(AsfReader, RejectsBadAxisAndNumbers) {
  auto axis = Parse(Skeleton(Bone("a").replace(Bone("a").find("XYZ"), 3, "XXY"), "    root a\n"));
  EXPECT_TRUE(HasDiag(axis.diagnostics, DiagCode::kAsfBadAxis, 15, Severity::kError));
  auto short_axis = Parse(Skeleton(Bone("a").replace(Bone("a").find("XYZ"), 3, "XY"), "    root a\n"));
  EXPECT_TRUE(HasDiag(short_axis.diagnostics, DiagCode::kAsfBadAxis, 15, Severity::kError));
  auto missing = Parse(Skeleton(Bone("a").replace(Bone("a").find("0 0 0 XYZ"), 9, "0 0"), "    root a\n"));
  EXPECT_TRUE(HasDiag(missing.diagnostics, DiagCode::kAsfSyntax, 15, Severity::kError));
  auto nan = Parse(Skeleton(Bone("a").replace(Bone("a").find("length 1"), 8, "length nan"), "    root a\n"));
  EXPECT_TRUE(HasDiag(nan.diagnostics, DiagCode::kAsfBadNumber, 14, Severity::kError));
  auto text = Parse(Skeleton(Bone("a").replace(Bone("a").find("1 0 0"), 5, "1 x 0"), "    root a\n"));
  EXPECT_TRUE(HasDiag(text.diagnostics, DiagCode::kAsfBadNumber, 13, Severity::kError));
  EXPECT_EQ(Find(text.diagnostics, DiagCode::kAsfBadNumber)->where.column, 17u);
  auto zero = Parse(Skeleton(Bone("a").replace(Bone("a").find("1 0 0"), 5, "0 0 0"), "    root a\n"));
  EXPECT_TRUE(zero.ok());
  EXPECT_TRUE(HasDiag(zero.diagnostics, DiagCode::kAsfBadDirection, 11, Severity::kWarning));
}

TEST(AsfReader, RejectsUnbalancedBeginEnd) {
  EXPECT_TRUE(AsfReports(":bonedata\n  begin\n    name a\n:hierarchy\n  begin\n    root a\n  end\n",
                         DiagCode::kAsfSyntax, 2, Severity::kError));
  EXPECT_TRUE(AsfReports(":bonedata\n  end\n:hierarchy\n  begin\n  end\n", DiagCode::kAsfSyntax, 2, Severity::kError));
  EXPECT_TRUE(AsfReports(":bonedata\n  begin\n    name a\n  begin\n    name b\n  end\n:hierarchy\n  begin\n  end\n",
                         DiagCode::kAsfSyntax, 4, Severity::kError));
  auto truncated = Parse(Skeleton(Bone("a"), "    root a\n").substr(0, 160));
  EXPECT_FALSE(truncated.ok());
}

TEST(AsfReader, ReportsMissingSectionsAndOrphans) {
  auto no_hierarchy = Parse(":bonedata\n" + Bone("a"));
  EXPECT_FALSE(no_hierarchy.ok());
  EXPECT_NE(Find(no_hierarchy.diagnostics, DiagCode::kAsfMissingSection), nullptr);
  auto orphan = Parse(Skeleton(Bone("a") + Bone("b"), "    root a\n"));
  ASSERT_TRUE(orphan.ok());
  EXPECT_TRUE(HasDiag(orphan.diagnostics, DiagCode::kAsfOrphanBone, 17, Severity::kWarning));
  EXPECT_EQ(orphan.value->bones[1].parent, -1);
  AsfAmcParseOptions strict;
  strict.strict = true;
  EXPECT_FALSE(Parse(Skeleton(Bone("a") + Bone("b"), "    root a\n"), strict).ok());
  auto unknown = Parse(Skeleton(Bone("a"), "    root a\n") + ":extras\n  anything here\n");
  EXPECT_TRUE(unknown.ok());
  EXPECT_TRUE(HasDiag(unknown.diagnostics, DiagCode::kAsfUnknownKeyword, 21, Severity::kWarning));
  auto twice = Parse(Skeleton(Bone("a"), "    root a\n") + ":bonedata\n");
  EXPECT_TRUE(HasDiag(twice.diagnostics, DiagCode::kAsfSyntax, 21, Severity::kError));
}

TEST(AsfReader, LimitsBoneCountAndDepthWithoutRecursion) {
  // A chain of 100,000 bones: over the joint limit, reported, no stack growth.
  std::string bones, hier;
  for (int i = 0; i < 100000; ++i) {
    bones += "  begin\n    name b" + std::to_string(i) + "\n  end\n";
    hier += "    " + (i == 0 ? std::string("root") : "b" + std::to_string(i - 1)) + " b" + std::to_string(i) + "\n";
  }
  auto big = Parse(":bonedata\n" + bones + ":hierarchy\n  begin\n" + hier + "  end\n");
  EXPECT_FALSE(big.ok());
  EXPECT_NE(Find(big.diagnostics, DiagCode::kLimitExceeded), nullptr);
  // A chain of 300 bones is over the default depth limit of 256.
  std::string b2, h2;
  for (int i = 0; i < 300; ++i) {
    b2 += Bone("b" + std::to_string(i));
    h2 += "    " + (i == 0 ? std::string("root") : "b" + std::to_string(i - 1)) + " b" + std::to_string(i) + "\n";
  }
  auto deep = Parse(Skeleton(b2, h2));
  EXPECT_FALSE(deep.ok());
  EXPECT_NE(Find(deep.diagnostics, DiagCode::kLimitExceeded), nullptr);
  AsfAmcParseOptions roomy;
  roomy.limits.max_depth = 400;
  EXPECT_TRUE(Parse(Skeleton(b2, h2), roomy).ok());
  AsfAmcParseOptions tight;
  tight.limits.max_token_bytes = 16;
  auto long_name = Parse(Skeleton(Bone(std::string(100, 'n')), "    root " + std::string(100, 'n') + "\n"), tight);
  EXPECT_TRUE(HasDiag(long_name.diagnostics, DiagCode::kLimitExceeded, 12, Severity::kError));
}

}  // namespace
}  // namespace mocap::formats
