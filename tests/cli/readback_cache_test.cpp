// SPDX-License-Identifier: MIT
// `mocap skin`'s vertex caches read without our readers: .pc2 and .mdd by decoders of their
// byte layouts (no independent reader of either ships with Debian), .exr by OpenEXR's own API
// (Imf::InputFile) and its JSON sidecar by nlohmann-json. Header fields say what was asked for,
// and every format holds the same vertices (the .pc2's are those three.js and Assimp read back
// from the .glb and the OBJ sequence, see readback_gltf_test and assimp_readback_test).
#include <gtest/gtest.h>

#ifdef MOCAP_HAVE_OPENEXR
#include <Imath/half.h>
#endif

#include "mocap/demo/demo_motion.h"
#include "readback_util.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct SkinFixture {
  fs::path dir, bvh, mesh;
  Motion walk;
  BoneMesh bones;
};

SkinFixture MakeFixture(const TempDirGuard& dir) {
  SkinFixture f{dir.path, dir.path / "walk.bvh", dir.path / "bones.obj", {}, {}};
  EXPECT_EQ(RunMocap("demo " + ShellQuote(f.bvh)).code, 0);
  Diagnostics d;
  f.walk = *demo::GenerateDemoWalk({}, d);
  f.bones = WriteBoneMeshObj(f.mesh, f.walk.skeleton);
  return f;
}

// `mocap skin` of the fixture to DIR/NAME with `options`.
void Skin(const SkinFixture& f, const std::string& name, const std::string& options = "") {
  const CliRun run = RunMocap("skin " + ShellQuote(f.bvh) + " --mesh " + ShellQuote(f.mesh) + " -o " +
                              ShellQuote(f.dir / name) + options);
  ASSERT_EQ(run.code, 0) << name << "\n" << run.err;
}

DecodedCache Decoded(const fs::path& path) {
  std::string error;
  const std::string bytes = ReadText(path);
  const DecodedCache c = path.extension() == ".pc2" ? DecodePc2(bytes, error) : DecodeMdd(bytes, error);
  EXPECT_EQ(error, "") << path;
  return c;
}

#ifdef MOCAP_HAVE_OPENEXR
// The sidecar of DIR/f.exr (float texels, normals): every documented key, with the texture's
// size, the motion's rate and frame times, and the exact bounds of the .pc2's positions; the
// normals texture has the same layout and holds unit normals.
void ExpectSidecar(const fs::path& dir, const DecodedCache& pc2, size_t nv) {
  const json j = json::parse(ReadText(dir / "f.json"), nullptr, false);
  ASSERT_FALSE(j.is_discarded());
  for (const char* key :
       {"format", "version", "vertex_count", "frame_count", "fps", "width", "height", "rows_per_frame", "layout",
        "content", "pixel_type", "bounds_min", "bounds_max", "positions_texture", "normals_texture", "times_s"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["format"], "mocapkit-vat");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["vertex_count"], nv);
  EXPECT_EQ(j["frame_count"], pc2.samples);
  EXPECT_EQ(j["fps"], 30.0);
  EXPECT_EQ(j["width"], nv);
  EXPECT_EQ(j["height"], pc2.samples);
  EXPECT_EQ(j["rows_per_frame"], 1);
  EXPECT_EQ(j["content"], "absolute");
  EXPECT_EQ(j["pixel_type"], "float");
  EXPECT_EQ(j["positions_texture"], "f.exr");
  EXPECT_EQ(j["normals_texture"], "f_normals.exr");
  ASSERT_EQ(j["times_s"].size(), pc2.samples);
  for (size_t k = 0; k < pc2.samples; ++k) EXPECT_DOUBLE_EQ(j["times_s"][k].get<double>(), k / 30.0);
  for (size_t c = 0; c < 3; ++c) {
    float lo = INFINITY, hi = -INFINITY;
    for (size_t i = c; i < pc2.positions.size(); i += 3) {
      lo = std::min(lo, pc2.positions[i]);
      hi = std::max(hi, pc2.positions[i]);
    }
    EXPECT_EQ(j["bounds_min"][c].get<double>(), lo) << c;
    EXPECT_EQ(j["bounds_max"][c].get<double>(), hi) << c;
  }
  std::string error;
  const ExrImage normals = ReadExrRgb(dir / "f_normals.exr", error);
  ASSERT_EQ(error, "");
  EXPECT_EQ(static_cast<size_t>(normals.width), nv);
  EXPECT_EQ(static_cast<size_t>(normals.height), pc2.samples);
  ErrorStats unit;
  for (size_t i = 0; i < normals.rgb.size(); i += 3) {
    unit.Add(std::abs(Vec3(normals.rgb[i], normals.rgb[i + 1], normals.rgb[i + 2]).norm() - 1.0));
  }
  EXPECT_LE(unit.max, 1e-6) << unit.Summary();
  // The other textures' sidecars say what they hold.
  const json h = json::parse(ReadText(dir / "h.json"), nullptr, false),
             o = json::parse(ReadText(dir / "o.json"), nullptr, false);
  ASSERT_FALSE(h.is_discarded() || o.is_discarded());
  EXPECT_EQ(h["pixel_type"], "half");
  EXPECT_EQ(h["width"], 50);
  EXPECT_EQ(h["rows_per_frame"], (nv + 49) / 50);
  EXPECT_EQ(o["content"], "offset_from_rest");
  EXPECT_TRUE(o["normals_texture"].is_null());
}
#endif  // MOCAP_HAVE_OPENEXR

// PC2: 61 samples of every vertex from frame 0, one frame apart; MDD: the same positions bit for
// bit, with the frame times in seconds; both as many points as the mesh has vertices. PC2's
// start and step follow --times and --fps.
TEST(CacheReadback, Pc2AndMddHeadersAndFrames) {
  const TempDirGuard dir("readback_cache_binary");
  const SkinFixture f = MakeFixture(dir);
  ASSERT_NO_FATAL_FAILURE(Skin(f, "s.pc2"));
  ASSERT_NO_FATAL_FAILURE(Skin(f, "s.mdd"));
  ASSERT_NO_FATAL_FAILURE(Skin(f, "late.pc2", " --times 0.5,0.6,0.7"));
  const DecodedCache pc2 = Decoded(f.dir / "s.pc2"), mdd = Decoded(f.dir / "s.mdd"), late = Decoded(f.dir / "late.pc2");
  const size_t nv = f.bones.positions.size() / 3;
  EXPECT_EQ(pc2.points, nv);
  EXPECT_EQ(pc2.samples, 61u);
  EXPECT_EQ(pc2.start_frame, 0.f);
  EXPECT_EQ(pc2.sample_rate, 1.f);
  EXPECT_EQ(mdd.points, nv);
  ASSERT_EQ(mdd.samples, 61u);
  for (size_t k = 0; k < mdd.samples; ++k) EXPECT_EQ(mdd.times_s[k], static_cast<float>(k / 30.0)) << k;
  EXPECT_EQ(mdd.positions, pc2.positions);
  // Evenly spaced times: sample k lies at frame start + k x step of the motion's 30 fps.
  EXPECT_EQ(late.samples, 3u);
  EXPECT_FLOAT_EQ(late.start_frame, 15.f);
  EXPECT_FLOAT_EQ(late.sample_rate, 3.f);
  ASSERT_NO_FATAL_FAILURE(Skin(f, "fast.pc2", " --fps 60"));
  const DecodedCache fast = Decoded(f.dir / "fast.pc2");
  EXPECT_EQ(fast.samples, 121u);
  EXPECT_EQ(fast.start_frame, 0.f);
  EXPECT_EQ(fast.sample_rate, 1.f);
  // Uneven times cannot be written: a warning, and under --strict no file.
  const std::string uneven = "skin " + ShellQuote(f.bvh) + " --mesh " + ShellQuote(f.mesh) + " --times 0,0.1,0.3 -o ";
  const CliRun warned = RunMocap(uneven + ShellQuote(f.dir / "uneven.pc2"));
  EXPECT_EQ(warned.code, 0) << warned.err;
  EXPECT_NE(warned.err.find("not evenly spaced"), std::string::npos) << warned.err;
  EXPECT_EQ(RunMocap(uneven + ShellQuote(f.dir / "strict.pc2") + " --strict").code, 3);
  EXPECT_FALSE(fs::exists(f.dir / "strict.pc2"));
  EXPECT_EQ(RunMocap(uneven + ShellQuote(f.dir / "uneven.mdd") + " --strict").code, 0);
  EXPECT_EQ(Decoded(f.dir / "uneven.mdd").times_s, (std::vector<float>{0.f, 0.1f, 0.3f}));
  // The cache moves the mesh: frame 0 is not the rest pose, and frames differ.
  ErrorStats moved;
  for (size_t i = 0; i < 3 * nv; ++i) moved.Add(std::abs(pc2.positions[60 * 3 * nv + i] - pc2.positions[i]));
  EXPECT_GT(moved.max, 100.0);  // the walk covers 220 cm in 2 s
}

#ifdef MOCAP_HAVE_OPENEXR
// The VAT's texels against the .pc2: float (exact), half with rows wrapping at --vat-width, and
// offsets from the rest mesh; the sidecar's documented keys with the texture's figures.
TEST(CacheReadback, ExrTexturesAndSidecar) {
  const TempDirGuard dir("readback_cache_exr");
  const SkinFixture f = MakeFixture(dir);
  ASSERT_NO_FATAL_FAILURE(Skin(f, "s.pc2"));
  ASSERT_NO_FATAL_FAILURE(Skin(f, "f.exr", " --vat-normals"));
  ASSERT_NO_FATAL_FAILURE(Skin(f, "h.exr", " --vat-half --vat-width 50"));
  ASSERT_NO_FATAL_FAILURE(Skin(f, "o.exr", " --vat-offsets"));
  const DecodedCache pc2 = Decoded(f.dir / "s.pc2");
  const size_t nv = f.bones.positions.size() / 3, frames = pc2.samples;
  ASSERT_GT(nv, 50u);
  struct Texture {
    const char* name;
    Imf::PixelType type;
    size_t width;
    bool offsets;
  };
  for (const Texture& t : {Texture{"f.exr", Imf::FLOAT, nv, false}, Texture{"h.exr", Imf::HALF, 50, false},
                           Texture{"o.exr", Imf::FLOAT, nv, true}}) {
    SCOPED_TRACE(t.name);
    std::string error;
    const ExrImage image = ReadExrRgb(f.dir / t.name, error);
    ASSERT_EQ(error, "");
    const size_t rows = (nv + t.width - 1) / t.width;
    ASSERT_EQ(static_cast<size_t>(image.width), t.width);
    ASSERT_EQ(static_cast<size_t>(image.height), frames * rows);
    EXPECT_EQ(image.channels, (std::vector<std::string>{"B", "G", "R"}));  // the header lists them sorted
    EXPECT_EQ(image.types, std::vector<Imf::PixelType>(3, t.type));
    ErrorStats err;
    for (size_t k = 0; k < frames; ++k) {
      for (size_t v = 0; v < nv; ++v) {
        const size_t texel = (k * rows + v / t.width) * t.width + v % t.width;
        for (size_t c = 0; c < 3; ++c) {
          float expected = pc2.positions[3 * (k * nv + v) + c];
          if (t.offsets) expected -= f.bones.positions[3 * v + c];
          if (t.type == Imf::HALF) expected = static_cast<float>(half(expected));
          err.Add(std::abs(image.rgb[3 * texel + c] - expected),
                  "frame " + std::to_string(k) + " vertex " + std::to_string(v));
        }
      }
      for (size_t x = nv % t.width ? nv % t.width : t.width; x < t.width; ++x) {  // the unused end of the last row
        for (size_t c = 0; c < 3; ++c) EXPECT_EQ(image.rgb[3 * ((k * rows + rows - 1) * t.width + x) + c], 0.f);
      }
    }
    // Offsets are the cache minus the rest positions, both float: a rounding of their difference.
    EXPECT_LE(err.max, t.offsets ? 1e-4 : 0.0) << err.Summary();
  }
  ExpectSidecar(f.dir, pc2, nv);
}
#endif  // MOCAP_HAVE_OPENEXR

}  // namespace
}  // namespace mocap::test
