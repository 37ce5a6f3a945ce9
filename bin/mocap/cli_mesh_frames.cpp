// SPDX-License-Identifier: MIT
#include "cli_mesh_frames.h"

#include <cstdio>

#include "mocap/frontend/mesh_rig.h"
#include "mocap/retarget/motion_driver.h"

namespace mocap::cli {

int SkinMeshFrames(const char* command, const std::string& mesh, const InputOptions& input, const std::string& motion_file,
                   Motion& motion, const std::vector<double>& times, CoordinateSystem (*view_of)(CoordinateSystem),
                   const std::function<int(const MeshFrames&)>& check, const MeshFrameFn& frame, MeshFrames& out) {
  frontend::MeshRigOptions options;
  options.strict = input.strict;
  options.limits = input.limits;
  frontend::MeshRig rig;
  Diagnostics diagnostics;
  std::string error;
  int rc = frontend::LoadMeshRig(mesh, options, &motion.skeleton, rig, diagnostics, error);
  PrintDiagnostics(diagnostics);
  if (rc != kExitOk) {
    if (!error.empty()) std::fprintf(stderr, "mocap %s: error: --mesh: %s\n", command, error.c_str());
    return rc;
  }
  out.skeleton = rig.skeleton;
  out.triangles = rig.Combined().triangles;
  out.vertex_count = rig.vertex_count();
  out.to_view = ChangeBetween(rig.skeleton.coords, view_of(rig.skeleton.coords));
  if (check) {
    if (rc = check(out); rc != kExitOk) return rc;
  }
  const std::string note = frontend::AlignMotionToRig(motion_file, rig, motion);
  if (!note.empty() && !QuietOutput()) std::fprintf(stderr, "mocap %s: note: %s\n", command, note.c_str());
  retarget::MotionDriver driver;
  retarget::DriveReport report;
  if (!driver.Init(rig.skeleton, motion, retarget::DriveOptions{}, report, diagnostics)) {
    PrintDiagnostics(diagnostics);
    return kExitBadInput;
  }
  std::vector<skin::Skinner> skinners;
  bool with_normals = false;
  std::vector<std::string> notes;
  rc = frontend::MakeSkinners(rig, skin::SkinnerOptions{}, input.strict, skinners, with_normals, notes, error);
  if (rc != kExitOk) {
    std::fprintf(stderr, "mocap %s: error: --mesh: %s\n", command, error.c_str());
    return rc;
  }
  const Skeleton& skeleton = rig.skeleton;
  std::vector<Mat4> model;
  std::vector<float> positions(rig.vertex_count() * 3);
  std::vector<Vec3> vertices, joints, sites;
  for (size_t i = 0; i < times.size(); ++i) {
    driver.Evaluate(times[i], model);
    size_t failed_mesh = 0;
    if (!frontend::SkinAll(skinners, rig, model, positions, {}, failed_mesh)) {
      std::fprintf(stderr, "mocap %s: error: --mesh: skinning failed on mesh %zu\n", command, failed_mesh);
      return kExitBadInput;
    }
    vertices.clear();
    joints.clear();
    sites.clear();
    for (size_t v = 0; v + 2 < positions.size(); v += 3) {
      vertices.push_back(out.to_view.Point(Vec3(positions[v], positions[v + 1], positions[v + 2])));
    }
    for (const Mat4& m : model) joints.push_back(out.to_view.Point(m.topRightCorner<3, 1>()));
    for (const EndSite& site : skeleton.end_sites) {
      const Mat4& m = model[static_cast<size_t>(site.parent)];
      sites.push_back(out.to_view.Point(m.topLeftCorner<3, 3>() * site.offset + m.topRightCorner<3, 1>()));
    }
    frame(i, vertices, joints, sites);
  }
  return kExitOk;
}

}  // namespace mocap::cli
