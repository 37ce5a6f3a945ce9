// SPDX-License-Identifier: MIT
// The sampling grid of a glTF animation without --sample-rate (DefaultGltfSampleGrid): the keys'
// own uniform grid, found within float32 precision, so that every key is reproduced; 30 fps when
// the keys lie on no grid.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>

#include "base64.h"
#include "mocap/formats/gltf.h"

namespace mocap::formats {
namespace {

using nlohmann::json;

using test::Base64;

// One node with a LINEAR translation track: key k at float32(time(k)) with value (k, 0, 0), so a
// reproduced key is recognizable by its x.
GltfCanonical CanonicalOfKeys(int keys, const std::function<double(int)>& time) {
  std::string bin;
  float last = 0;
  for (int k = 0; k < keys; ++k) {
    last = static_cast<float>(time(k));
    bin.append(reinterpret_cast<const char*>(&last), 4);
  }
  for (int k = 0; k < keys; ++k) {
    const float v[3] = {static_cast<float>(k), 0, 0};
    bin.append(reinterpret_cast<const char*>(v), 12);
  }
  const size_t times_bytes = static_cast<size_t>(keys) * 4;
  const json doc = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"name", "mover"}}}},
      {"buffers", {{{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + Base64(bin)}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", times_bytes}},
        {{"buffer", 0}, {"byteOffset", times_bytes}, {"byteLength", bin.size() - times_bytes}}}},
      {"accessors",
       {{{"bufferView", 0}, {"componentType", 5126}, {"count", keys}, {"type", "SCALAR"}, {"min", {0}}, {"max", {last}}},
        {{"bufferView", 1}, {"componentType", 5126}, {"count", keys}, {"type", "VEC3"}}}},
      {"animations",
       {{{"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}}}},
         {"samplers", {{{"input", 0}, {"output", 1}, {"interpolation", "LINEAR"}}}}}}},
  };
  const std::string text = doc.dump();
  auto asset = ParseGltf(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()), "grid.gltf",
                         {}, GltfReadOptions{});
  EXPECT_TRUE(asset.ok()) << asset.diagnostics.FormatAll();
  auto canonical = ToCanonical(*asset.value, {});
  EXPECT_TRUE(canonical.value.has_value()) << canonical.diagnostics.FormatAll();
  return std::move(*canonical.value);
}

// Every frame is key k exactly (x == k), not an interpolation next to it.
void ExpectEveryKeyReproduced(const Clip& clip, int keys) {
  ASSERT_EQ(clip.frame_count, keys);
  for (int k = 0; k < keys; ++k) ASSERT_EQ(clip.translation(k, 0).x(), static_cast<double>(k)) << "frame " << k;
}

TEST(GltfSampleGrid, BvhFrameTimeOf0_0083333IsItsOwnGrid) {
  // What `mocap convert 01_01.bvh out.glb` writes: float32(k x 0.0083333), which is not k / 120
  // (9e-5 s apart after 2751 frames) nor on a 30 fps grid.
  const int keys = 2752;
  const GltfCanonical c = CanonicalOfKeys(keys, [](int k) { return k * 0.0083333; });
  const Clip& clip = c.clips.at(0);
  EXPECT_NEAR(clip.frame_time_s, 0.0083333, 2 * 0x1p-24 * 23 / (keys - 1));  // two float32 keys over the span
  EXPECT_FALSE(clip.rate.is_rational()) << clip.rate.ToString();  // 1/120 misses the late keys
  EXPECT_NEAR(clip.rate.fps() * clip.frame_time_s, 1.0, 1e-12);  // the rate is 1 / step
  ExpectEveryKeyReproduced(clip, keys);
}

TEST(GltfSampleGrid, FilmRateIsDetectedAsRational) {
  const int keys = 600;
  const GltfCanonical c = CanonicalOfKeys(keys, [](int k) { return k * 1001.0 / 24000.0; });
  const Clip& clip = c.clips.at(0);
  EXPECT_EQ(clip.rate.ToString(), "24000/1001");
  EXPECT_NEAR(clip.frame_time_s, 1001.0 / 24000.0, 2 * 0x1p-24 * 25 / (keys - 1));
  ExpectEveryKeyReproduced(clip, keys);
}

TEST(GltfSampleGrid, ExactRateGridIsRational) {
  const int keys = 241;
  const GltfCanonical c = CanonicalOfKeys(keys, [](int k) { return k / 120.0; });
  const Clip& clip = c.clips.at(0);
  EXPECT_EQ(clip.rate.ToString(), "120");
  ExpectEveryKeyReproduced(clip, keys);
}

TEST(GltfSampleGrid, NonUniformKeysFallBackTo30Fps) {
  // Steps of 0.1 s but one key at 0.3137 s: off any grid of 1000 fps or coarser.
  const double times[] = {0.0, 0.1, 0.2, 0.3137, 0.4};
  const GltfCanonical c = CanonicalOfKeys(5, [&](int k) { return times[k]; });
  const Clip& clip = c.clips.at(0);
  EXPECT_EQ(clip.rate.ToString(), "30");
  EXPECT_EQ(clip.frame_time_s, 1.0 / 30.0);
  EXPECT_EQ(clip.frame_count, 13);  // 0.4 s at 30 fps: frames 0..12
}

}  // namespace
}  // namespace mocap::formats
