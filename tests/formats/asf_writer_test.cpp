// SPDX-License-Identifier: MIT
// ASF/AMC writers and conversions: document round trips, ASF/AMC -> ASF/AMC through the
// canonical model, AMC -> BVH -> FK, BVH -> ASF/AMC -> FK, auto-pairing.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "mocap/formats/asf_amc.h"
#include "mocap/formats/bvh.h"
#include "mocap/demo/demo_motion.h"
#include "mocap/formats/motion_io.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "test_data.h"
#include "test_math.h"

namespace mocap::formats {
namespace {

namespace fs = std::filesystem;

// Conversions between float64 representations (quaternions <-> Euler, 12-digit AMC values):
// the bar for AMC <-> BVH FK agreement.
constexpr double kConvertTol = 1e-6;
// AMC values after the canonical round trip: equal to the written 6-7 digits and far beyond.
constexpr double kValueRelTol = 1e-9;

struct Pair {
  std::string amc, asf;
};

// Every shared ASF/AMC pair (from the oracle JSONs) plus our own fixtures.
std::vector<Pair> AllPairs() {
  std::vector<Pair> out;
  for (const auto& p : test::FilesWithExtension(test::SharedOracles() / "asf_amc", ".json")) {
    auto j = nlohmann::json::parse(test::ReadText(p), nullptr, false);
    if (j.is_discarded() || !j.contains("asf")) continue;
    out.push_back({(test::SharedData() / j["data"].get<std::string>()).string(),
                   (test::SharedData() / j["asf"].get<std::string>()).string()});
  }
  const fs::path own = test::OwnData() / "asf_amc";
  out.push_back({(own / "lower_case_axis_first.amc").string(), (own / "lower_case_axis_first.asf").string()});
  out.push_back({(own / "unusual_root.amc").string(), (own / "unusual_root.asf").string()});
  return out;
}

// Loads the pair's AMC with its ASF into `loaded` and saves it to `path` with its source's
// layout (SaveOptions::source), the result in `saved`; both must succeed.
void LoadAndSave(const Pair& p, const std::string& path, ParseResult<LoadedMotion>& loaded, Diagnostics& saved) {
  LoadOptions lo;
  lo.skeleton_path = p.asf;
  loaded = LoadMotion(p.amc, lo);
  ASSERT_TRUE(loaded.ok()) << loaded.diagnostics.FormatAll();
  SaveOptions so;
  so.source = &loaded.value->source;
  saved = SaveMotion(path, loaded.value->motion, so);
  ASSERT_FALSE(saved.HasErrors()) << saved.FormatAll();
}

void ExpectSameAsf(const AsfDocument& a, const AsfDocument& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.version, b.version);
  EXPECT_EQ(a.units.mass, b.units.mass);
  EXPECT_EQ(a.units.length, b.units.length);
  EXPECT_EQ(a.units.angle, b.units.angle);
  EXPECT_EQ(a.units.other, b.units.other);
  EXPECT_EQ(a.documentation, b.documentation);
  EXPECT_EQ(a.root.order, b.root.order);
  EXPECT_EQ(a.root.axis, b.root.axis);
  EXPECT_EQ(a.root.position, b.root.position);
  EXPECT_EQ(a.root.orientation, b.root.orientation);
  ASSERT_EQ(a.bones.size(), b.bones.size());
  for (size_t i = 0; i < a.bones.size(); ++i) {
    const AsfBone &x = a.bones[i], &y = b.bones[i];
    SCOPED_TRACE(x.name);
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.direction, y.direction);
    EXPECT_EQ(x.length, y.length);
    EXPECT_EQ(x.axis, y.axis);
    EXPECT_EQ(x.axis_order, y.axis_order);
    EXPECT_EQ(x.dofs, y.dofs);
    ASSERT_EQ(x.limits.size(), y.limits.size());
    for (size_t k = 0; k < x.limits.size(); ++k) {
      EXPECT_EQ(x.limits[k].min, y.limits[k].min);
      EXPECT_EQ(x.limits[k].max, y.limits[k].max);
    }
    EXPECT_EQ(x.bodymass, y.bodymass);
    EXPECT_EQ(x.cofmass, y.cofmass);
    EXPECT_EQ(x.parent, y.parent);
  }
  EXPECT_EQ(a.canonical_order, b.canonical_order);
}

// Joint origins and end sites by name (end sites by their parent joint's name) for one frame.
std::map<std::string, Vec3> Points(const Motion& m, int64_t frame) {
  std::vector<Vec3> joints, sites;
  FramePositions(m.skeleton, m.clip, frame, joints, sites);
  std::map<std::string, Vec3> out;
  for (int32_t j = 0; j < m.skeleton.joint_count(); ++j) out[m.skeleton.names[static_cast<size_t>(j)]] = joints[static_cast<size_t>(j)];
  for (size_t e = 0; e < sites.size(); ++e) {
    out["end of " + m.skeleton.names[static_cast<size_t>(m.skeleton.end_sites[e].parent)]] = sites[e];
  }
  return out;
}

// Max distance over all frames between the points `a` has and their namesakes in `b`
// (`a_root` renames a's root joint, for a BVH "Hips" that is bone "Hips" under the ASF root).
double MaxFkDistance(const Motion& a, const Motion& b, bool require_all = true) {
  EXPECT_EQ(a.clip.frame_count, b.clip.frame_count);
  double max = 0;
  for (int64_t f = 0; f < std::min(a.clip.frame_count, b.clip.frame_count); ++f) {
    const auto pa = Points(a, f), pb = Points(b, f);
    for (const auto& [name, p] : pa) {
      const auto it = pb.find(name);
      if (it == pb.end()) {
        if (require_all) {
          ADD_FAILURE() << "no '" << name << "' in the converted motion";
          return INFINITY;
        }
        continue;
      }
      max = std::max(max, (p - it->second).norm());
    }
  }
  return max;
}

// Byte equality of two (large) texts; on failure names the first differing line.
::testing::AssertionResult SameText(const std::string& a, const std::string& b) {
  if (a == b) return ::testing::AssertionSuccess();
  size_t i = 0;
  while (i < a.size() && i < b.size() && a[i] == b[i]) ++i;
  const size_t start = a.rfind('\n', i == 0 ? 0 : i - 1);
  const size_t from = start == std::string::npos ? 0 : start + 1;
  return ::testing::AssertionFailure() << "texts differ at byte " << i << ": '" << a.substr(from, a.find('\n', i) - from)
                                       << "' vs '" << b.substr(from, b.find('\n', i) - from) << "'";
}

TEST(AsfWriter, DocumentRoundTripIsLosslessAndIdempotent) {
  MOCAP_REQUIRE_SHARED();
  for (const Pair& p : AllPairs()) {
    SCOPED_TRACE(p.amc);
    auto asf = ParseAsf(test::ReadText(p.asf), p.asf, {});
    ASSERT_TRUE(asf.ok()) << asf.diagnostics.FormatAll();
    const std::string w1 = WriteAsf(*asf.value);
    auto again = ParseAsf(w1, "w1.asf", {});
    ASSERT_TRUE(again.ok()) << again.diagnostics.FormatAll() << w1;
    ExpectSameAsf(*asf.value, *again.value);
    EXPECT_EQ(WriteAsf(*again.value), w1);
    auto amc = ParseAmc(test::ReadText(p.amc), p.amc, *asf.value, {});
    ASSERT_TRUE(amc.ok()) << amc.diagnostics.FormatAll();
    const std::string m1 = WriteAmc(*amc.value);
    auto amc2 = ParseAmc(m1, "w1.amc", *again.value, {});
    ASSERT_TRUE(amc2.ok()) << amc2.diagnostics.FormatAll();
    EXPECT_EQ(amc2.value->values, amc.value->values);
    EXPECT_EQ(amc2.value->frame_labels, amc.value->frame_labels);
    EXPECT_EQ(amc2.value->line_order, amc.value->line_order);
    EXPECT_EQ(amc2.value->comments, amc.value->comments);
    EXPECT_EQ(amc2.value->angle_unit, amc.value->angle_unit);
    EXPECT_EQ(WriteAmc(*amc2.value), m1);
  }
}

TEST(AsfAmcIo, RoundTripThroughCanonicalKeepsTheFiles) {
  MOCAP_REQUIRE_SHARED();
  const fs::path dir = test::TempDir("asf_round_trip");
  for (const Pair& p : AllPairs()) {
    SCOPED_TRACE(p.amc);
    const std::string out_amc = (dir / "out.amc").string();
    ParseResult<LoadedMotion> loaded;
    Diagnostics saved;
    ASSERT_NO_FATAL_FAILURE(LoadAndSave(p, out_amc, loaded, saved));
    EXPECT_EQ(saved.warning_count(), 0u) << saved.FormatAll();
    ASSERT_TRUE(fs::exists(dir / "out.asf"));
    // Same bones, order, dof lists, limits, units.
    auto original_asf = ParseAsf(test::ReadText(p.asf), p.asf, {});
    auto written_asf = ParseAsf(test::ReadText(dir / "out.asf"), "out.asf", {});
    ASSERT_TRUE(written_asf.ok()) << written_asf.diagnostics.FormatAll();
    ExpectSameAsf(*original_asf.value, *written_asf.value);
    // Motion values equal far below the printed precision of the source.
    auto original_amc = ParseAmc(test::ReadText(p.amc), p.amc, *original_asf.value, {});
    auto written_amc = ParseAmc(test::ReadText(out_amc), out_amc, *written_asf.value, {});
    ASSERT_TRUE(written_amc.ok()) << written_amc.diagnostics.FormatAll();
    const auto& va = original_amc.value->values;
    const auto& vb = written_amc.value->values;
    ASSERT_EQ(va.size(), vb.size());
    size_t exact = 0;
    double worst = 0;
    for (size_t i = 0; i < va.size(); ++i) {
      exact += va[i] == vb[i];
      worst = std::max(worst, std::abs(va[i] - vb[i]) / std::max(1.0, std::abs(va[i])));
    }
    std::printf("[round trip] %s: %zu of %zu values identical, worst relative difference %.2e\n", p.amc.c_str(), exact,
                va.size(), worst);
    EXPECT_LE(worst, kValueRelTol);
    // Writing is idempotent: loading the written pair and saving it again gives the same bytes.
    LoadOptions lo2;
    lo2.skeleton_path = (dir / "out.asf").string();
    auto reloaded = LoadMotion(out_amc, lo2);
    ASSERT_TRUE(reloaded.ok()) << reloaded.diagnostics.FormatAll();
    EXPECT_LE(MaxFkDistance(loaded.value->motion, reloaded.value->motion), 1e-9);
    SaveOptions so2;
    so2.source = &reloaded.value->source;
    so2.skeleton_out_path = (dir / "again.asf").string();
    ASSERT_FALSE(SaveMotion((dir / "again.amc").string(), reloaded.value->motion, so2).HasErrors());
    EXPECT_TRUE(SameText(test::ReadText(dir / "again.amc"), test::ReadText(out_amc)));
    EXPECT_TRUE(SameText(test::ReadText(dir / "again.asf"), test::ReadText(dir / "out.asf")));
  }
  fs::remove_all(dir);
}

TEST(AsfAmcIo, AmcToBvhMatchesAmcFk) {
  MOCAP_REQUIRE_SHARED();
  const fs::path dir = test::TempDir("amc_to_bvh");
  for (const Pair& p : AllPairs()) {
    SCOPED_TRACE(p.amc);
    const std::string bvh_path = (dir / "out.bvh").string();
    ParseResult<LoadedMotion> amc;
    Diagnostics saved;
    ASSERT_NO_FATAL_FAILURE(LoadAndSave(p, bvh_path, amc, saved));
    auto bvh = LoadMotion(bvh_path, {});
    ASSERT_TRUE(bvh.ok()) << bvh.diagnostics.FormatAll();
    const double err = MaxFkDistance(amc.value->motion, bvh.value->motion);
    std::printf("[amc->bvh] %s: max FK difference %.3e\n", p.amc.c_str(), err);
    EXPECT_LE(err, kConvertTol);
    // The BVH channels express the dofs exactly: as many rotation channels as rotation dofs
    // for a bone with a zero axis, none for a bone without dofs.
    auto asf = ParseAsf(test::ReadText(p.asf), p.asf, {});
    auto doc = ParseBvh(test::ReadText(bvh_path), bvh_path, {});
    ASSERT_TRUE(doc.ok()) << doc.diagnostics.FormatAll();
    for (const AsfBone& b : asf.value->bones) {
      const bool zero_axis = b.axis[0] == 0 && b.axis[1] == 0 && b.axis[2] == 0;
      bool has_translation = false;
      for (AsfDof d : b.dofs) has_translation |= !IsRotationDof(d);
      if (b.parent >= 0) {
        for (AsfDof d : asf.value->bones[static_cast<size_t>(b.parent)].dofs) has_translation |= d == AsfDof::kL;
      }
      if (!zero_axis || has_translation) continue;
      for (const auto& j : doc.value->joints) {
        if (j.name == b.name) {
          EXPECT_EQ(j.channels.size(), b.dofs.size()) << b.name;
        }
      }
    }
  }
  fs::remove_all(dir);
}

struct BvhCase {
  std::string name;
  Motion motion;
  SourceInfo source;
};

std::vector<BvhCase> BvhCases() {
  std::vector<BvhCase> out;
  for (const fs::path& p : {test::SharedData() / "bvh" / "cmu_cgspeed" / "01_01.bvh",
                            test::SharedData() / "bvh" / "bandai_namco" / "dataset-2_wave-left-hand_active_011.bvh"}) {
    auto loaded = LoadMotion(p.string(), {});
    EXPECT_TRUE(loaded.ok()) << p << loaded.diagnostics.FormatAll();
    if (loaded.ok()) out.push_back({p.filename().string(), std::move(loaded.value->motion), std::move(loaded.value->source)});
  }
  Diagnostics d;
  auto demo = demo::GenerateDemoWalk({}, d);
  EXPECT_TRUE(demo.has_value()) << d.FormatAll();
  if (demo) out.push_back({"demo walk", std::move(*demo), demo::DemoWalkSourceInfo()});
  return out;
}

TEST(AsfAmcIo, BvhToAsfAmcMatchesBvhFk) {
  MOCAP_REQUIRE_SHARED();
  const fs::path dir = test::TempDir("bvh_to_amc");
  for (BvhCase& c : BvhCases()) {
    SCOPED_TRACE(c.name);
    for (bool with_source : {true, false}) {
      SaveOptions so;
      so.source = with_source ? &c.source : nullptr;
      const std::string amc_path = (dir / "out.amc").string();
      const Diagnostics saved = SaveMotion(amc_path, c.motion, so);
      ASSERT_FALSE(saved.HasErrors()) << saved.FormatAll();
      LoadOptions lo;
      lo.skeleton_path = (dir / "out.asf").string();
      lo.fps = c.motion.clip.rate.fps() > 0 ? c.motion.clip.rate : FrameRate::FromFps(1.0 / c.motion.clip.frame_time_s);
      auto back = LoadMotion(amc_path, lo);
      ASSERT_TRUE(back.ok()) << back.diagnostics.FormatAll();
      const double err = MaxFkDistance(c.motion, back.value->motion);
      std::printf("[bvh->amc] %s (%s): max FK difference %.3e\n", c.name.c_str(), with_source ? "source order" : "rx ry rz",
                  err);
      EXPECT_LE(err, kConvertTol);
      // With the source's channel order the AMC angles are the BVH's own numbers.
      auto asf = ParseAsf(test::ReadText(dir / "out.asf"), "out.asf", {});
      ASSERT_TRUE(asf.ok());
      for (const AsfBone& b : asf.value->bones) {
        for (AsfDof d : b.dofs) EXPECT_NE(d, AsfDof::kL);
        EXPECT_EQ(b.axis, (std::array<double, 3>{0, 0, 0}));
      }
    }
  }
  fs::remove_all(dir);
}

TEST(AsfAmcIo, AutoPairsTheOnlyFittingSkeleton) {
  const fs::path dir = test::TempDir("asf_pairing");
  const fs::path own = test::OwnData() / "asf_amc";
  fs::copy_file(own / "unusual_root.amc", dir / "take.amc");
  fs::copy_file(own / "unusual_root.asf", dir / "body.asf");
  fs::copy_file(own / "lower_case_axis_first.asf", dir / "other.asf");  // does not fit
  auto one = LoadMotion((dir / "take.amc").string(), {});
  ASSERT_TRUE(one.ok()) << one.diagnostics.FormatAll();
  bool noted = false;
  for (const Diagnostic& d : one.diagnostics.items()) noted |= d.code == DiagCode::kAmcPairing && d.severity == Severity::kNote;
  EXPECT_TRUE(noted) << one.diagnostics.FormatAll();
  EXPECT_DOUBLE_EQ(one.value->motion.clip.frame_time_s, 1.0 / 120.0);
  // Two skeletons fit and neither name begins the AMC's: refused, both named.
  fs::copy_file(own / "unusual_root.asf", dir / "copy.asf");
  auto two = LoadMotion((dir / "take.amc").string(), {});
  ASSERT_FALSE(two.ok());
  EXPECT_NE(two.diagnostics.FormatAll().find("AMC010"), std::string::npos) << two.diagnostics.FormatAll();
  EXPECT_NE(two.diagnostics.FormatAll().find("copy.asf"), std::string::npos);
  // A skeleton whose stem begins the AMC's name breaks the tie (CMU: 01.asf for 01_01.amc).
  fs::copy_file(own / "unusual_root.asf", dir / "tak.asf");
  auto prefixed = LoadMotion((dir / "take.amc").string(), {});
  ASSERT_TRUE(prefixed.ok()) << prefixed.diagnostics.FormatAll();
  EXPECT_NE(prefixed.diagnostics.FormatAll().find("tak.asf"), std::string::npos);
  // None fits.
  const fs::path lonely = test::TempDir("asf_pairing_none");
  fs::copy_file(own / "unusual_root.amc", lonely / "take.amc");
  auto none = LoadMotion((lonely / "take.amc").string(), {});
  EXPECT_FALSE(none.ok());
  fs::remove_all(dir);
  fs::remove_all(lonely);
}

TEST(AsfAmcIo, PairsCmuTakesBySubjectName) {
  MOCAP_REQUIRE_SHARED();
  auto loaded = LoadMotion((test::SharedData() / "asf_amc" / "cmu" / "01_01.amc").string(), {});
  ASSERT_TRUE(loaded.ok()) << loaded.diagnostics.FormatAll();
  EXPECT_NE(loaded.diagnostics.FormatAll().find("01.asf"), std::string::npos);
  EXPECT_EQ(loaded.value->source.format, FileFormat::kAmc);
  EXPECT_NE(loaded.value->source.units.find("length 0.45"), std::string::npos);
}

TEST(AsfAmcIo, AsfAloneIsTheRestPoseAndAsfOutputDropsFrames) {
  const fs::path own = test::OwnData() / "asf_amc";
  LoadOptions lo;
  lo.fps = FrameRate::Rational(30, 1);
  auto rest = LoadMotion((own / "out_of_order_hierarchy.asf").string(), lo);
  ASSERT_TRUE(rest.ok()) << rest.diagnostics.FormatAll();
  EXPECT_EQ(rest.value->motion.clip.frame_count, 1);
  EXPECT_EQ(rest.value->source.format, FileFormat::kAsf);
  // BVH-style channels per joint: rz -> Zrotation; a dofless bone has none.
  EXPECT_EQ(rest.value->source.channels[1], (std::vector<std::string>{"Zrotation"}));
  EXPECT_TRUE(rest.value->source.channels[4].empty());
  const fs::path dir = test::TempDir("asf_only");
  lo.skeleton_path = (own / "unusual_root.asf").string();
  auto moving = LoadMotion((own / "unusual_root.amc").string(), lo);
  ASSERT_TRUE(moving.ok());
  const Diagnostics d = SaveMotion((dir / "skel.asf").string(), moving.value->motion, {});
  EXPECT_FALSE(d.HasErrors());
  EXPECT_EQ(d.warning_count(), 1u) << d.FormatAll();
  EXPECT_TRUE(fs::exists(dir / "skel.asf"));
  SaveOptions strict;
  strict.strict = true;
  EXPECT_TRUE(SaveMotion((dir / "strict.asf").string(), moving.value->motion, strict).HasErrors());
  EXPECT_FALSE(fs::exists(dir / "strict.asf"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mocap::formats
