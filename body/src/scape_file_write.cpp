// SPDX-License-Identifier: MIT
// Writing .scape files (layout in scape_file.h).
#include <bit>
#include <vector>

#include "mocap/base/file_io.h"
#include "mocap/base/json_document.h"
#include "mocap/body/scape_file.h"
#include "scape_file_layout.h"

namespace mocap::body {
namespace {

using internal::kScapeArrayCount;
using internal::kScapeArrays;

JsonDocument Vector(const Vec3& v) { return JsonDocument::array({v.x(), v.y(), v.z()}); }

JsonDocument SkeletonJson(const Skeleton& s) {
  JsonDocument out = JsonDocument::object();
  out["coordinates"] = {{"meters_per_unit", s.coords.meters_per_unit},
                        {"unit_origin", OriginName(s.coords.unit_origin)},
                        {"up", AxisName(s.coords.axes.up)},
                        {"forward", AxisName(s.coords.axes.forward)},
                        {"handedness", s.coords.axes.handedness == Handedness::kRight ? "right" : "left"},
                        {"axes_origin", OriginName(s.coords.axes_origin)}};
  JsonDocument joints = JsonDocument::array();
  for (int32_t j = 0; j < s.joint_count(); ++j) {
    const Transform& t = s.rest_local[static_cast<size_t>(j)];
    const Quat& q = t.rotation;
    joints.push_back({{"name", s.names[static_cast<size_t>(j)]},
                      {"parent", s.parents[static_cast<size_t>(j)]},
                      {"translation", Vector(t.translation)},
                      {"rotation", JsonDocument::array({q.x(), q.y(), q.z(), q.w()})},
                      {"scale", Vector(t.scale)}});
  }
  out["joints"] = std::move(joints);
  JsonDocument end_sites = JsonDocument::array();
  for (const EndSite& e : s.end_sites)
    end_sites.push_back({{"parent", e.parent}, {"offset", Vector(e.offset)}, {"name", e.name}});
  out["end_sites"] = std::move(end_sites);
  return out;
}

JsonDocument HeaderWithoutArrays(const ScapeModel& m) {
  const internal::ScapeCounts c = internal::CountsOf(m);
  JsonDocument header = JsonDocument::object();
  header["format"] = internal::kScapeFormatName;
  header["version"] = kScapeFileVersion;
  header["counts"] = {{"vertices", c.vertices},
                      {"triangles", c.triangles},
                      {"parts", c.parts},
                      {"joints", c.joints},
                      {"shape_components", c.shape_components}};
  header["skeleton"] = SkeletonJson(m.skeleton);
  JsonDocument parts = JsonDocument::array();
  for (const ScapePart& p : m.parts) {
    parts.push_back({{"name", p.name},
                     {"driving_joint", p.driving_joint},
                     {"regression_joints", JsonDocument::array({p.regression_joints[0], p.regression_joints[1]})}});
  }
  header["parts"] = std::move(parts);
  return header;
}

// Offsets of the arrays after a header of `header_bytes`, each at a multiple of 8.
std::vector<uint64_t> ArrayOffsets(const ScapeModel& m, uint64_t header_bytes) {
  std::vector<uint64_t> offsets;
  uint64_t at = internal::kScapePreambleBytes + header_bytes;
  for (size_t a = 0; a < kScapeArrayCount; ++a) {
    at = internal::AlignTo8(at);
    offsets.push_back(at);
    at += *internal::ArrayBytes(a, internal::CountsOf(m));
  }
  return offsets;
}

void AppendArray(const ScapeModel& m, size_t array, std::string& out) {
  const auto ref = internal::ArrayOf(m, array);
  const bool little = std::endian::native == std::endian::little;
  if (ref.f64) {
    if (little)
      out.append(reinterpret_cast<const char*>(ref.f64->data()), 8 * ref.f64->size());
    else
      for (double x : *ref.f64) internal::AppendLittleEndian(out, std::bit_cast<uint64_t>(x), 8);
  } else {
    if (little)
      out.append(reinterpret_cast<const char*>(ref.u32->data()), 4 * ref.u32->size());
    else
      for (uint32_t x : *ref.u32) internal::AppendLittleEndian(out, x, 4);
  }
}

}  // namespace

std::optional<std::string> EncodeScapeModel(const ScapeModel& model, std::string* error) {
  if (std::string e = model.Validate(); !e.empty()) {
    if (error) *error = e;
    return std::nullopt;
  }
  JsonDocument header = HeaderWithoutArrays(model);
  // The offsets are in the header whose length moves them: lay out again until the length holds
  // (it only grows with the offsets' digits, so this ends after a few rounds).
  std::string text;
  std::vector<uint64_t> offsets;
  for (uint64_t header_bytes = 0;; header_bytes = text.size()) {
    offsets = ArrayOffsets(model, header_bytes);
    JsonDocument arrays = JsonDocument::object();
    for (size_t a = 0; a < kScapeArrayCount; ++a) {
      arrays[kScapeArrays[a].name] = {{"type", kScapeArrays[a].type == internal::ScapeValueType::kF64 ? "f64" : "u32"},
                                      {"offset", offsets[a]},
                                      {"length", *internal::ArrayBytes(a, internal::CountsOf(model))}};
    }
    header["arrays"] = std::move(arrays);
    try {
      text = header.dump();
    } catch (const nlohmann::json::exception&) {  // type_error 316: a name that is not UTF-8
      if (error) *error = "a joint or part name is not valid UTF-8";
      return std::nullopt;
    }
    if (text.size() == header_bytes) break;
  }
  std::string out(internal::kScapeMagic, sizeof internal::kScapeMagic);
  internal::AppendLittleEndian(out, text.size(), 8);
  out += text;
  for (size_t a = 0; a < kScapeArrayCount; ++a) {
    out.resize(offsets[a], '\0');
    AppendArray(model, a, out);
  }
  return out;
}

bool WriteScapeModel(const ScapeModel& model, const std::string& path, Diagnostics& diagnostics) {
  std::string error;
  const std::optional<std::string> bytes = EncodeScapeModel(model, &error);
  if (!bytes) {
    diagnostics.Error(DiagCode::kBodyModelData, SourceLocation::File(path), error);
    return false;
  }
  return WriteFileBytes(path, *bytes, diagnostics);
}

}  // namespace mocap::body
