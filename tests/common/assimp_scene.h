// SPDX-License-Identifier: MIT
// A file as Assimp's own importer reads it (Assimp::Importer and its aiScene, not our
// formats/assimp wrapper): nodes by name, and their world transforms under animation 0 at any
// time, composed from the channels' keys (linear between keys, clamped at the ends). The
// independent reader of the read-back tests (Collada, BVH, OBJ, FBX outputs).
#pragma once

#include <assimp/config.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <filesystem>
#include <functional>
#include <map>
#include <string>

#include "mocap/skeleton/conventions.h"

namespace mocap::test {

inline Mat4 FromAi(const aiMatrix4x4& m) {
  Mat4 r;
  r << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4;
  return r;
}

class AssimpScene {
 public:
  // `configure` sets importer properties before the file is read.
  explicit AssimpScene(const std::filesystem::path& path, unsigned flags = 0,
                       const std::function<void(Assimp::Importer&)>& configure = {}) {
    if (configure) configure(importer_);
    scene_ = importer_.ReadFile(path.string(), flags);
    if (!scene_) return;
    Index(scene_->mRootNode);
    if (scene_->mNumAnimations > 0) {
      const aiAnimation& a = *scene_->mAnimations[0];
      ticks_per_second_ = a.mTicksPerSecond;
      for (unsigned c = 0; c < a.mNumChannels; ++c) channels_[a.mChannels[c]->mNodeName.C_Str()] = a.mChannels[c];
    }
  }
  const aiScene* scene() const { return scene_; }
  std::string error() const { return importer_.GetErrorString(); }
  double ticks_per_second() const { return ticks_per_second_; }
  size_t node_count() const { return nodes_.size(); }
  const aiNode* Node(const std::string& name) const {
    const auto it = nodes_.find(name);
    return it == nodes_.end() ? nullptr : it->second;
  }
  const aiNodeAnim* Channel(const std::string& name) const {
    const auto it = channels_.find(name);
    return it == channels_.end() ? nullptr : it->second;
  }
  // World transform of every node at `seconds` on the animation's time line.
  std::map<const aiNode*, Mat4> World(double seconds) const {
    std::map<const aiNode*, Mat4> world;
    Pose(scene_->mRootNode, Mat4::Identity(), seconds * ticks_per_second_, world);
    return world;
  }

 private:
  template <class Key, class Value, class Mix>
  static Value Sample(const Key* keys, unsigned count, double ticks, Value fallback, Mix mix) {
    if (count == 0) return fallback;
    if (ticks <= keys[0].mTime) return keys[0].mValue;
    unsigned lo = 0, hi = count - 1;
    if (ticks >= keys[hi].mTime) return keys[hi].mValue;
    while (hi - lo > 1) {
      const unsigned mid = (lo + hi) / 2;
      (keys[mid].mTime <= ticks ? lo : hi) = mid;
    }
    return mix(keys[lo].mValue, keys[hi].mValue, (ticks - keys[lo].mTime) / (keys[hi].mTime - keys[lo].mTime));
  }
  void Index(const aiNode* node) {
    nodes_.emplace(node->mName.C_Str(), node);
    for (unsigned c = 0; c < node->mNumChildren; ++c) Index(node->mChildren[c]);
  }
  void Pose(const aiNode* node, const Mat4& parent, double ticks, std::map<const aiNode*, Mat4>& world) const {
    Mat4 local = FromAi(node->mTransformation);
    if (const aiNodeAnim* ch = Channel(node->mName.C_Str())) {
      aiVector3D rest_t, rest_s;
      aiQuaternion rest_r;
      node->mTransformation.Decompose(rest_s, rest_r, rest_t);
      const auto lerp = [](const aiVector3D& a, const aiVector3D& b, double u) {
        return a + static_cast<float>(u) * (b - a);
      };
      const auto slerp = [](const aiQuaternion& a, const aiQuaternion& b, double u) {
        aiQuaternion q;
        aiQuaternion::Interpolate(q, a, b, static_cast<float>(u));
        return q;
      };
      const aiVector3D t = Sample(ch->mPositionKeys, ch->mNumPositionKeys, ticks, rest_t, lerp);
      const aiQuaternion r = Sample(ch->mRotationKeys, ch->mNumRotationKeys, ticks, rest_r, slerp);
      const aiVector3D s = Sample(ch->mScalingKeys, ch->mNumScalingKeys, ticks, rest_s, lerp);
      local = FromAi(aiMatrix4x4(s, r, t));
    }
    const Mat4 w = parent * local;
    world[node] = w;
    for (unsigned c = 0; c < node->mNumChildren; ++c) Pose(node->mChildren[c], w, ticks, world);
  }

  Assimp::Importer importer_;
  const aiScene* scene_ = nullptr;
  double ticks_per_second_ = 0;
  std::map<std::string, const aiNode*> nodes_;
  std::map<std::string, const aiNodeAnim*> channels_;
};

}  // namespace mocap::test
