// SPDX-License-Identifier: MIT
// OpenEXR vertex animation textures: round trips and hostile input (built with OpenEXR only).
#include <gtest/gtest.h>

#ifdef MOCAP_HAVE_OPENEXR

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>

#include "mesh_test_util.h"
#include "mocap/formats/vat.h"
#include "test_data.h"

namespace mocap::formats {
namespace {

using test_util::RandomCache;

TEST(VatCache, FloatAbsoluteRoundTripIsExactAndWrapsRows) {
  const auto dir = test::TempDir("vat");
  const std::string path = (dir / "anim.exr").string();
  const VertexCache c = RandomCache(10, 3, true, 2);
  VatOptions o;
  o.max_width = 4;  // 10 vertices -> 3 rows per frame
  o.write_normals = true;
  const Diagnostics d = WriteVat(path, c, {}, o);
  ASSERT_FALSE(d.HasErrors()) << d.FormatAll();
  VatInfo info;
  auto r = ReadVat(path, {}, &info);
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(info.width, 4u);
  EXPECT_EQ(info.rows_per_frame, 3u);
  EXPECT_EQ(info.height, 9u);
  EXPECT_EQ(r.value->positions, c.positions);
  EXPECT_EQ(r.value->normals, c.normals);
  EXPECT_EQ(r.value->times_s, c.times_s);
  // Sidecar bounds enclose the data.
  ASSERT_EQ(info.bounds_min.size(), 3u);
  for (size_t i = 0; i < c.positions.size(); ++i) {
    EXPECT_LE(info.bounds_min[i % 3], c.positions[i]);
    EXPECT_GE(info.bounds_max[i % 3], c.positions[i]);
  }
}

TEST(VatCache, HalfOffsetsFromRestRoundTripWithinHalfPrecision) {
  const auto dir = test::TempDir("vath");
  const std::string path = (dir / "anim.exr").string();
  VertexCache c = RandomCache(50, 4, false, 3);
  std::vector<float> rest(c.positions.begin(), c.positions.begin() + 150);
  for (size_t i = 0; i < c.positions.size(); ++i) c.positions[i] = rest[i % 150] + 0.01f * static_cast<float>(i % 7);
  VatOptions o;
  o.half = true;
  o.offsets_from_rest = true;
  ASSERT_FALSE(WriteVat(path, c, rest, o).HasErrors());
  EXPECT_TRUE(ReadVat(path, {}).diagnostics.HasErrors());  // offsets need the rest positions
  auto r = ReadVat(path, rest);
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  for (size_t i = 0; i < c.positions.size(); ++i) {
    // Offsets below 0.07: half keeps 11 bits -> error < 0.07 * 2^-11 plus the float add.
    ASSERT_NEAR(r.value->positions[i], c.positions[i], 5e-5) << i;
  }
}

TEST(VatCache, RejectsInconsistentSidecar) {
  const auto dir = test::TempDir("vatbad");
  const std::string path = (dir / "anim.exr").string();
  ASSERT_FALSE(WriteVat(path, RandomCache(5, 2, false, 4), {}, VatOptions{}).HasErrors());
  const std::string sidecar = VatSidecarPath(path);
  auto j = nlohmann::json::parse(test::ReadText(sidecar));
  j["height"] = 7;
  std::ofstream(sidecar) << j.dump();
  auto r = ReadVat(path, {});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.diagnostics.items()[0].where.json_pointer, "/width");
  j["height"] = 2;
  j["vertex_count"] = 4;  // texture says 5 wide
  j["width"] = 4;
  std::ofstream(sidecar) << j.dump();
  EXPECT_FALSE(ReadVat(path, {}).ok());
  std::ofstream(path, std::ios::binary) << "not an exr";
  j["vertex_count"] = 5;
  j["width"] = 5;
  std::ofstream(sidecar) << j.dump();
  r = ReadVat(path, {});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.diagnostics.items()[0].code, DiagCode::kCacheFormat);
}

}  // namespace
}  // namespace mocap::formats

#endif  // MOCAP_HAVE_OPENEXR
