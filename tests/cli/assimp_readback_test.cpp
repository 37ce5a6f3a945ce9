// SPDX-License-Identifier: MIT
// The CLI's Collada, BVH and OBJ-sequence outputs read by Assimp's own importers (Assimp::Importer
// and its aiScene, not our formats/assimp wrapper): the node hierarchy holds every joint under
// its parent and every End Site, the transforms of animation 0 at each frame give our model's
// world poses, and every OBJ frame holds the vertices of the .pc2 that `mocap skin` writes.
#include <gtest/gtest.h>

#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/scene.h>

#include <limits>
#include <map>
#include <utility>

#include "assimp_scene.h"
#include "mocap/demo/demo_motion.h"
#include "readback_util.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

// An imported file and its nodes' world transforms under animation 0.
class AssimpPoses : public AssimpScene {
 public:
  explicit AssimpPoses(const fs::path& path)
      : AssimpScene(path, 0, [](Assimp::Importer& importer) {
          importer.SetPropertyInteger(AI_CONFIG_IMPORT_NO_SKELETON_MESHES, 1);  // BVH: no stick-figure mesh
        }) {}
};

Quat RotationOf(const Mat4& m) {
  Mat3 r = m.topLeftCorner<3, 3>();
  for (int c = 0; c < 3; ++c) r.col(c).normalize();
  return Quat(r).normalized();
}

// Every joint of `model` is the node of its name under its parent's node (a root under no
// joint), every End Site a non-joint child of its joint (in order); at model sample s the nodes'
// world transforms at `seconds[s]` equal the model's poses within the tolerances (file units).
void ExpectPosesMatchModel(const AssimpPoses& file, const FkModel& model, const std::vector<double>& seconds,
                           double position_tolerance, double angle_tolerance) {
  ASSERT_TRUE(file.scene()) << file.error();
  ASSERT_GT(file.ticks_per_second(), 0);
  ASSERT_FALSE(model.joints.empty());
  ASSERT_EQ(seconds.size(), model.times.size());
  std::vector<const aiNode*> joint(model.joints.size());
  std::map<std::string, std::vector<const aiNode*>> sites;  // per joint name, its non-joint children
  for (size_t j = 0; j < model.joints.size(); ++j) {
    joint[j] = file.Node(model.joints[j]);
    ASSERT_TRUE(joint[j]) << "no node " << model.joints[j];
    const aiNode* parent = joint[j]->mParent;
    if (model.parents[j].empty()) {
      EXPECT_TRUE(!parent || model.Joint(parent->mName.C_Str()) < 0)
          << model.joints[j] << " under " << parent->mName.C_Str();
    } else {
      ASSERT_TRUE(parent);
      EXPECT_EQ(std::string(parent->mName.C_Str()), model.parents[j]) << model.joints[j];
    }
    for (unsigned c = 0; c < joint[j]->mNumChildren; ++c) {
      const aiNode* child = joint[j]->mChildren[c];
      if (model.Joint(child->mName.C_Str()) < 0) sites[model.joints[j]].push_back(child);
    }
  }
  std::vector<const aiNode*> site(model.end_sites.size());
  for (size_t e = 0; e < site.size(); ++e) {
    auto& candidates = sites[model.end_sites[e].parent];
    ASSERT_FALSE(candidates.empty()) << "End Site of " << model.end_sites[e].parent;
    site[e] = candidates.front();
    candidates.erase(candidates.begin());
  }
  ErrorStats pos, angle;
  for (size_t s = 0; s < seconds.size(); ++s) {
    const auto world = file.World(seconds[s]);
    const std::string at = " at sample " + std::to_string(s);
    for (size_t j = 0; j < joint.size(); ++j) {
      const Mat4& w = world.at(joint[j]);
      pos.Add((Vec3(w.topRightCorner<3, 1>()) - model.positions[s][j]).norm(), model.joints[j] + at);
      angle.Add(RotationAngle(RotationOf(w), model.rotations[s][j]), model.joints[j] + at);
    }
    for (size_t e = 0; e < site.size(); ++e) {
      pos.Add((Vec3(world.at(site[e]).topRightCorner<3, 1>()) - model.end_sites[e].positions[s]).norm(),
              "End Site of " + model.end_sites[e].parent + at);
    }
  }
  std::printf(
      "[readback] Assimp vs model, %zu samples: max position error %.3g (extent %.3g) at %s, rotation %.3g rad\n",
      seconds.size(), pos.max, model.extent, pos.max_at.c_str(), angle.max);
  EXPECT_LE(pos.max, position_tolerance) << pos.Summary();
  EXPECT_LE(angle.max, angle_tolerance) << angle.Summary();
}

// Assimp holds float32: about 1e-7 of the extent per value, a few times that along a chain
// (measured: 1.2e-7 of the extent, 4.8e-7 rad); a wrong channel, order, offset or unit is off
// by far more.
constexpr double kPositionRel = 2e-6;
constexpr double kAngleRad = 5e-6;

// Frames of the 61-frame walk that are checked: both ends, neighbours and the middle.
const std::vector<int> kFrames = {0, 1, 17, 30, 44, 59, 60};

// Frame f of the sequence "seq_###.obj".
std::string ObjFrameName(size_t f) {
  char name[32];
  std::snprintf(name, sizeof name, "seq_%03zu.obj", f);
  return name;
}

std::string FramesArg(const std::vector<int>& frames) {
  std::string out;
  for (int f : frames) out += (out.empty() ? "" : ",") + std::to_string(f);
  return out;
}

struct Walk {
  fs::path bvh;
  Motion motion;
};

Walk DemoWalk(const TempDirGuard& dir) {
  Walk w{dir.path / "walk.bvh", {}};
  EXPECT_EQ(RunMocap("demo " + ShellQuote(w.bvh)).code, 0);
  Diagnostics d;
  w.motion = *demo::GenerateDemoWalk({}, d);
  return w;
}

// The walk's frames as seconds.
std::vector<double> Seconds(const Walk& w, const std::vector<int>& frames) {
  std::vector<double> out;
  for (int f : frames) out.push_back(f * w.motion.clip.frame_time_s);
  return out;
}

TEST(AssimpReadback, ColladaFromDemoAndConvert) {
  const TempDirGuard dir("readback_assimp_dae");
  const Walk walk = DemoWalk(dir);
  ASSERT_EQ(RunMocap("demo " + ShellQuote(dir.path / "demo.dae")).code, 0);
  ASSERT_EQ(RunMocap("convert " + ShellQuote(walk.bvh) + " " + ShellQuote(dir.path / "c.dae") + " --units cm").code, 0);
  // Collada is metres, +y up; the model in metres.
  const FkModel model = RunFk(ShellQuote(walk.bvh) + " --units cm --out-units m --frames " + FramesArg(kFrames));
  for (const char* name : {"demo.dae", "c.dae"}) {
    SCOPED_TRACE(name);
    const AssimpPoses file(dir.path / name);
    ASSERT_TRUE(file.scene()) << file.error();
    ASSERT_EQ(file.scene()->mNumAnimations, 1u);
    ExpectPosesMatchModel(file, model, Seconds(walk, kFrames), kPositionRel * model.extent, kAngleRad);
  }
}

// The demo's own BVH against the walk it generates (in process, no BVH reader of ours), and
// conversions against `mocap fk` of their source: rotation orders, a frame range, metres with
// +z up, and 60 fps (every second frame interpolates the source).
TEST(AssimpReadback, BvhFromDemoAndConvert) {
  const TempDirGuard dir("readback_assimp_bvh");
  const Walk walk = DemoWalk(dir);
  {
    SCOPED_TRACE("demo");
    const Skeleton& skeleton = walk.motion.skeleton;
    FkModel model;
    model.joints = skeleton.names;
    for (int32_t p : skeleton.parents) model.parents.push_back(p < 0 ? "" : skeleton.names[static_cast<size_t>(p)]);
    for (const EndSite& site : skeleton.end_sites) {
      model.end_sites.push_back({skeleton.names[static_cast<size_t>(site.parent)], {}});
    }
    Eigen::AlignedBox3d box;
    for (int f : kFrames) {
      std::vector<Vec3> joints, sites;
      FramePositions(skeleton, walk.motion.clip, f, joints, sites);
      for (const Vec3& p : joints) box.extend(p);
      for (size_t e = 0; e < sites.size(); ++e) box.extend(model.end_sites[e].positions.emplace_back(sites[e]));
      model.positions.push_back(joints);
      auto& q = model.rotations.emplace_back();
      for (const Mat4& w : AnimatedModelTransforms(skeleton, walk.motion.clip, f, f + 1)) q.push_back(RotationOf(w));
      model.times.push_back(f * walk.motion.clip.frame_time_s);
    }
    model.extent = box.diagonal().norm();
    ExpectPosesMatchModel(AssimpPoses(walk.bvh), model, model.times, kPositionRel * model.extent, kAngleRad);
  }
  struct Case {
    const char* name;
    std::string convert_options, fk_options;
    std::vector<double> output_seconds;  // of the output frames that correspond to the model's samples
  };
  const std::vector<double> at = Seconds(walk, kFrames);
  std::vector<double> range_seconds;  // --frames 10:40 keeps source frame f as output frame f - 10
  for (int f : {10, 11, 25, 40}) range_seconds.push_back((f - 10) * walk.motion.clip.frame_time_s);
  std::vector<double> doubled;  // at 60 fps, source time t is output frame 2t*30
  for (double t : {0.0, 0.5 / 30, 17.5 / 30, 1.0, 59.5 / 30, 2.0}) doubled.push_back(t);
  const std::vector<Case> cases = {
      {"xyz.bvh", " --rotation-order XYZ", " --frames " + FramesArg(kFrames), at},
      {"auto.bvh", " --rotation-order auto", " --frames " + FramesArg(kFrames), at},
      {"range.bvh", " --frames 10:40", " --frames 10,11,25,40", range_seconds},
      {"zup.bvh", " --units cm --out-units m --out-up z",
       " --units cm --out-units m --out-up z --frames " + FramesArg(kFrames), at},
      {"60.bvh", " --fps 60", " --times " + TimesArg(doubled), doubled},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const CliRun run =
        RunMocap("convert " + ShellQuote(walk.bvh) + " " + ShellQuote(dir.path / c.name) + c.convert_options);
    ASSERT_EQ(run.code, 0) << run.err;
    const FkModel model = RunFk(ShellQuote(walk.bvh) + c.fk_options);
    ExpectPosesMatchModel(AssimpPoses(dir.path / c.name), model, c.output_seconds, kPositionRel * model.extent,
                          kAngleRad);
  }
}

// The retarget onto MakeHuman's skeleton as Collada and as BVH, against our reading of the BVH.
TEST(AssimpReadback, ColladaAndBvhFromRetarget) {
  MOCAP_REQUIRE_SHARED();
  const TempDirGuard dir("readback_assimp_retarget");
  const Walk walk = DemoWalk(dir);
  const fs::path target = SharedData() / "body_models" / "makehuman" / "default.mhskel";
  for (const char* out : {"r.bvh", "r.dae"}) {
    const CliRun run = RunMocap("retarget " + ShellQuote(walk.bvh) + " --to " + ShellQuote(target) + " -o " +
                                ShellQuote(dir.path / out));
    ASSERT_EQ(run.code, 0) << out << "\n" << run.err;
  }
  const FkModel bvh_model = RunFk(ShellQuote(dir.path / "r.bvh") + " --frames " + FramesArg(kFrames));
  ExpectPosesMatchModel(AssimpPoses(dir.path / "r.bvh"), bvh_model, Seconds(walk, kFrames),
                        kPositionRel * bvh_model.extent, kAngleRad);
  // The BVH holds the target's decimetres, undeclared; Collada metres.
  const FkModel metres =
      RunFk(ShellQuote(dir.path / "r.bvh") + " --units dm --out-units m --frames " + FramesArg(kFrames));
  ExpectPosesMatchModel(AssimpPoses(dir.path / "r.dae"), metres, Seconds(walk, kFrames), kPositionRel * metres.extent,
                        kAngleRad);
}

// `mocap skin` with an OBJ body to an OBJ sequence and to .pc2: Assimp's OBJ importer reads
// every frame file as the body's triangles, corner by corner (it does not index vertices), at
// the positions of that frame of the .pc2, as printed (shortest text of each float); the
// sequence ends after the last frame. With OpenEXR, the normals equal those of the VAT's
// normals texture (read with OpenEXR's API).
TEST(AssimpReadback, ObjSequenceFromSkin) {
  const TempDirGuard dir("readback_assimp_obj");
  const Walk walk = DemoWalk(dir);
  const BoneMesh mesh = WriteBoneMeshObj(dir.path / "bones.obj", walk.motion.skeleton);
  std::vector<std::pair<std::string, std::string>> outputs = {{"seq_###.obj", ""}, {"s.pc2", ""}};
#ifdef MOCAP_HAVE_OPENEXR
  outputs.emplace_back("s.exr", " --vat-normals");
#endif
  for (const auto& [out, options] : outputs) {
    const CliRun run = RunMocap("skin " + ShellQuote(walk.bvh) + " --mesh " + ShellQuote(dir.path / "bones.obj") +
                                " -o " + ShellQuote(dir.path / out) + options);
    ASSERT_EQ(run.code, 0) << out << "\n" << run.err;
  }
  std::string error;
  const DecodedCache pc2 = DecodePc2(ReadText(dir.path / "s.pc2"), error);
  ASSERT_EQ(error, "");
  const size_t nv = mesh.positions.size() / 3, frames = static_cast<size_t>(walk.motion.clip.frame_count);
  ASSERT_EQ(pc2.points, nv);
  ASSERT_EQ(pc2.samples, frames);
  EXPECT_FALSE(fs::exists(dir.path / ObjFrameName(frames)));
#ifdef MOCAP_HAVE_OPENEXR
  const ExrImage normals = ReadExrRgb(dir.path / "s_normals.exr", error);
  ASSERT_EQ(error, "");
  ASSERT_EQ(normals.rgb.size(), 3 * nv * frames);  // one row of nv texels per frame
#endif
  ErrorStats position, normal;
  for (size_t f = 0; f < frames; ++f) {
    const fs::path path = dir.path / ObjFrameName(f);
    Assimp::Importer importer;
    const aiScene* scene = importer.ReadFile(path.string(), 0);
    ASSERT_TRUE(scene) << path << ": " << importer.GetErrorString();
    size_t triangle = 0;
    for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
      const aiMesh& am = *scene->mMeshes[m];
      ASSERT_TRUE(am.HasNormals()) << path;
      for (unsigned k = 0; k < am.mNumFaces; ++k, ++triangle) {
        ASSERT_EQ(am.mFaces[k].mNumIndices, 3u) << path;
        ASSERT_LT(triangle, mesh.triangles.size() / 3) << path;
        for (unsigned c = 0; c < 3; ++c) {
          const unsigned i = am.mFaces[k].mIndices[c];
          const size_t v = mesh.triangles[3 * triangle + c];
          const float* expected = &pc2.positions[3 * (f * nv + v)];
          const std::string at = path.filename().string() + " vertex " + std::to_string(v);
          const Vec3 read(am.mVertices[i].x, am.mVertices[i].y, am.mVertices[i].z);
          position.Add((read - Vec3(expected[0], expected[1], expected[2])).norm(), at);
#ifdef MOCAP_HAVE_OPENEXR
          const float* n = &normals.rgb[3 * (f * nv + v)];
          normal.Add((Vec3(am.mNormals[i].x, am.mNormals[i].y, am.mNormals[i].z) - Vec3(n[0], n[1], n[2])).norm(), at);
#endif
        }
      }
    }
    EXPECT_EQ(triangle, mesh.triangles.size() / 3) << path;
  }
  std::printf("[readback] OBJ sequence via Assimp vs .pc2: max %.3g (mesh units); normals vs VAT: max %.3g\n",
              position.max, normal.max);
  // Assimp's float parser may round the shortest text differently by an ulp or so.
  double largest = 0;
  for (float x : pc2.positions) largest = std::max(largest, std::abs(static_cast<double>(x)));
  EXPECT_LE(position.max, 4 * std::numeric_limits<float>::epsilon() * largest) << position.Summary();
  EXPECT_LE(normal.max, 4 * std::numeric_limits<float>::epsilon()) << normal.Summary();
}

}  // namespace
}  // namespace mocap::test
