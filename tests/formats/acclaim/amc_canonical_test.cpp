// SPDX-License-Identifier: MIT
// The AMC conversion takes the sines and cosines of its rotation dofs for batches of frames at
// once (skin::SinCos, vectorized: within 3 ulp of the C library's). Every rotation must stay
// the one composed a dof at a time with std::sin and std::cos, R = C * M * C^-1 with M the dofs'
// rotations in listed order (the later on the left), to within a few ulp of double precision:
// far inside float32 (6e-8), what every output format stores.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "mocap/formats/asf_amc.h"
#include "mocap/skeleton/euler.h"
#include "test_data.h"

namespace mocap::formats {
namespace {

double AngleFactor(AngleUnit unit) { return unit == AngleUnit::kDegrees ? kDegToRad : 1.0; }

Quat AxisRotation(int axis, double angle_rad) {
  Vec3 v = Vec3::Zero();
  v[axis] = std::sin(0.5 * angle_rad);
  return QuatFromXYZW(v.x(), v.y(), v.z(), std::cos(0.5 * angle_rad));
}

// M of `dofs` from the row's values starting at `first`.
Quat DofRotation(const std::vector<AsfDof>& dofs, const double* row, double k) {
  Quat m = QuatIdentity();
  for (size_t i = 0; i < dofs.size(); ++i) {
    if (IsRotationDof(dofs[i])) m = AxisRotation(DofAxis(dofs[i]), row[i] * k) * m;
  }
  return m;
}

// The largest component difference of `a` and `b` (or -b: a rotation's two signs).
double Difference(const Quat& a, const Quat& b) {
  return std::min((a.coeffs() - b.coeffs()).cwiseAbs().maxCoeff(), (a.coeffs() + b.coeffs()).cwiseAbs().maxCoeff());
}

// The largest difference of any rotation of `amc`'s canonical clip from the one composed a dof
// at a time.
double WorstRotation(const AsfDocument& asf, const AmcDocument& amc, const std::string& label) {
  const ParseResult<Motion> motion = ToCanonical(asf, &amc, FrameRate::Rational(120, 1), label);
  EXPECT_TRUE(motion.ok()) << label << ": " << motion.diagnostics.FormatAll();
  if (!motion.ok()) return INFINITY;
  const Clip& clip = motion.value->clip;
  EXPECT_EQ(clip.frame_count, amc.frame_count()) << label;
  const double asf_k = AngleFactor(asf.units.angle_unit());
  const double amc_k = AngleFactor(amc.angle_unit.value_or(asf.units.angle_unit()));
  const Quat root_c = QuatFromEuler(Vec3(asf.root.orientation[0], asf.root.orientation[1], asf.root.orientation[2]) * asf_k, asf.root.axis).normalized();
  double worst = 0;
  for (int64_t f = 0; f < clip.frame_count; ++f) {
    const double* row = amc.values.data() + static_cast<size_t>(f) * amc.values_per_frame;
    // A track that is missing or of another value count leaves its joint unrotated (M = 1).
    Quat root_m = QuatIdentity();
    if (const auto t = amc.FindTrack("root"); t && amc.tracks[*t].value_count == asf.root.order.size()) {
      root_m = DofRotation(asf.root.order, row + amc.tracks[*t].first_value, amc_k);
    }
    worst = std::max(worst, Difference((root_c * root_m * root_c.conjugate()).normalized(), clip.rotations[clip.index(f, 0)]));
    for (size_t j = 0; j < asf.canonical_order.size(); ++j) {
      const AsfBone& bone = asf.bones[static_cast<size_t>(asf.canonical_order[j])];
      const auto t = amc.FindTrack(bone.name);
      const Quat c = QuatFromEuler(Vec3(bone.axis[0], bone.axis[1], bone.axis[2]) * asf_k, bone.axis_order).normalized();
      const bool tracked = t && amc.tracks[*t].value_count == bone.dofs.size();
      const Quat m = tracked ? DofRotation(bone.dofs, row + amc.tracks[*t].first_value, amc_k) : QuatIdentity();
      const Quat expected = (c * m * c.conjugate()).normalized();
      worst = std::max(worst, Difference(expected, clip.rotations[clip.index(f, static_cast<int32_t>(j + 1))]));
    }
  }
  return worst;
}

constexpr double kUlps = 1e-15;  // a few ulp of a unit quaternion's components

// A skeleton of every dof order, axis order and root order, and 300 frames (past the batches of
// the conversion, and not a multiple of them) of angles in every range.
TEST(AmcCanonical, EveryRotationIsTheOneComposedDofByDofWithinAFewUlp) {
  const std::string asf_text =
      ":version 1.10\n:name t\n:units\n  angle deg\n:root\n  order RZ TX RY TY RX TZ\n  axis ZYX\n  position 1 2 3\n"
      "  orientation 10 -20 30\n:bonedata\n"
      "  begin\n    name a\n    direction 0 1 0\n    length 2\n    axis 15 25 -35 XYZ\n    dof rx ry rz\n  end\n"
      "  begin\n    name b\n    direction 1 0 0\n    length 1\n    axis -90 0 45 ZXY\n    dof rz rx\n  end\n"
      "  begin\n    name c\n    direction 0 0 1\n    length 1\n    axis 0 0 0 YZX\n    dof ry\n  end\n"
      "  begin\n    name d\n    direction 0 1 1\n    length 1\n    axis 1 2 3 XZY\n    dof tx rz ry rx\n  end\n"
      ":hierarchy\n  begin\n    root a\n    a b c\n    c d\n  end\n";
  const ParseResult<AsfDocument> asf = ParseAsf(asf_text, "t.asf", {});
  ASSERT_TRUE(asf.ok()) << asf.diagnostics.FormatAll();
  std::string amc_text = ":FULLY-SPECIFIED\n:DEGREES\n";
  uint64_t state = 0x2545f4914f6cdd1du;
  auto angle = [&] {
    state = state * 6364136223846793005u + 1442695040888963407u;
    const uint32_t r = static_cast<uint32_t>(state >> 33);
    if (r % 11 == 0) return std::string(r % 2 ? "-0" : "180");
    return std::to_string(static_cast<double>(static_cast<int32_t>(r % 2000001) - 1000000) / 1777.0);
  };
  for (int f = 1; f <= 300; ++f) {
    amc_text += std::to_string(f) + "\n";
    amc_text += "root " + angle() + " 1 " + angle() + " 2 " + angle() + " 3\n";
    amc_text += "a " + angle() + " " + angle() + " " + angle() + "\n";
    amc_text += "b " + angle() + " " + angle() + "\n";
    amc_text += "c " + angle() + "\n";
    amc_text += "d 0.5 " + angle() + " " + angle() + " " + angle() + "\n";
  }
  const ParseResult<AmcDocument> amc = ParseAmc(amc_text, "t.amc", *asf.value, {});
  ASSERT_TRUE(amc.ok()) << amc.diagnostics.FormatAll();
  ASSERT_EQ(amc.value->frame_count(), 300);
  const double worst = WorstRotation(*asf.value, *amc.value, "t.amc");
  std::printf("generated: worst component difference %.3g\n", worst);
  EXPECT_LE(worst, kUlps);
  // Documents built in code whose tracks the conversion skips (a bone's missing, another's of the
  // wrong value count, the root's missing): the half angles of the others still line up.
  auto without = [&](const char* name, bool drop) {
    AmcDocument d = *amc.value;
    const auto t = d.FindTrack(name);
    EXPECT_TRUE(t.has_value()) << name;
    if (!t) return d;
    if (drop) {
      d.tracks.erase(d.tracks.begin() + *t);
    } else {
      d.tracks[*t].value_count -= 1;
    }
    return d;
  };
  for (const auto& [name, drop] : std::vector<std::pair<const char*, bool>>{{"b", true}, {"a", false}, {"root", true}, {"d", false}}) {
    const AmcDocument skipped = without(name, drop);
    const double w = WorstRotation(*asf.value, skipped, std::string("t.amc without ") + name);
    EXPECT_LE(w, kUlps) << name << (drop ? " missing" : " of the wrong value count");
  }
  {
    AmcDocument none = without("root", true);
    for (const char* name : {"a", "b", "c", "d"}) none.tracks.erase(none.tracks.begin() + *none.FindTrack(name));
    EXPECT_LE(WorstRotation(*asf.value, none, "t.amc without tracks"), kUlps);
  }
}

TEST(AmcCanonical, EverySharedMotionIsTheOneComposedDofByDofWithinAFewUlp) {
  MOCAP_REQUIRE_SHARED();
  const auto amcs = test::FilesWithExtension(test::SharedData() / "asf_amc", ".amc");
  ASSERT_FALSE(amcs.empty());
  size_t checked = 0;
  for (const std::filesystem::path& path : amcs) {
    // Its skeleton: the first .asf of its folder that reads it without an error.
    std::optional<AsfDocument> asf;
    std::optional<AmcDocument> amc;
    for (const std::filesystem::path& asf_path : test::FilesWithExtension(path.parent_path(), ".asf")) {
      if (asf_path.parent_path() != path.parent_path()) continue;
      ParseResult<AsfDocument> skeleton = ParseAsf(test::ReadText(asf_path), asf_path.filename().string(), {});
      if (!skeleton.ok()) continue;
      ParseResult<AmcDocument> motion = ParseAmc(test::ReadText(path), path.filename().string(), *skeleton.value, {});
      if (!motion.ok() || motion.diagnostics.HasErrors()) continue;
      asf = std::move(*skeleton.value);
      amc = std::move(*motion.value);
      break;
    }
    if (!asf) continue;
    const double worst = WorstRotation(*asf, *amc, path.filename().string());
    std::printf("%s: %lld frames, worst component difference %.3g\n", path.filename().string().c_str(),
                static_cast<long long>(amc->frame_count()), worst);
    EXPECT_LE(worst, kUlps) << path;
    ++checked;
  }
  EXPECT_GE(checked, 3u);
}

}  // namespace
}  // namespace mocap::formats
