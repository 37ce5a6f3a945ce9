// SPDX-License-Identifier: MIT
// Double-precision LBS and rigid skinning over the scalar kernel templates.
#include "skinning_double.h"

#include "skinning_scalar.h"

namespace mocap::skin::internal {
namespace {

// Double-precision LBS (rigid when `rigid` is non-empty) of every vertex.
template <int K>
void LbsDoubleRange(std::span<const Eigen::Matrix4d> palette, const SkinningInfluences& w,
                    std::span<const uint16_t> rigid, const SkinningStreams& s) {
  const bool normals = !s.in_normals.empty();
  for (size_t v = 0; v < s.in_positions.size() / 3; ++v) {
    const BlendedT<double> b = rigid.empty()
        ? BlendMatrices<K, double, true>(palette.data(), w.joint_indices.data() + v * K, w.joint_weights.data() + v * K)
        : BlendedT<double>{Col(palette[rigid[v]], 0), Col(palette[rigid[v]], 1), Col(palette[rigid[v]], 2),
                           Col(palette[rigid[v]], 3)};
    Store3(s.out_positions.data() + 3 * v, TransformPoint(b, s.in_positions.data() + 3 * v));
    if (normals) Store3(s.out_normals.data() + 3 * v, TransformNormal(b, s.in_normals.data() + 3 * v));
  }
}

}  // namespace

bool SkinLinearDouble(std::span<const Eigen::Matrix4d> palette, const SkinningInfluences& influences,
                      std::span<const uint16_t> rigid_joints, const SkinningStreams& streams) {
  const size_t n = VertexCount(streams.in_positions);
  if (!StreamsOk(n, streams.in_positions, streams.out_positions, streams.in_normals, streams.out_normals)) return false;
  if (!rigid_joints.empty()) {
    if (rigid_joints.size() != n || MaxIndex(rigid_joints) >= palette.size()) return false;
    LbsDoubleRange<1>(palette, influences, rigid_joints, streams);
    return true;
  }
  if (!InfluencesOk(influences.influences_per_vertex, influences.joint_indices, influences.joint_weights, n,
                    palette.size())) {
    return false;
  }
  switch (influences.influences_per_vertex) {
    case 1: LbsDoubleRange<1>(palette, influences, {}, streams); break;
    case 2: LbsDoubleRange<2>(palette, influences, {}, streams); break;
    case 3: LbsDoubleRange<3>(palette, influences, {}, streams); break;
    case 4: LbsDoubleRange<4>(palette, influences, {}, streams); break;
    case 5: LbsDoubleRange<5>(palette, influences, {}, streams); break;
    case 6: LbsDoubleRange<6>(palette, influences, {}, streams); break;
    case 7: LbsDoubleRange<7>(palette, influences, {}, streams); break;
    default: LbsDoubleRange<8>(palette, influences, {}, streams); break;
  }
  return true;
}

}  // namespace mocap::skin::internal
