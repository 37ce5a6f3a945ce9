// SPDX-License-Identifier: MIT
// mocapkit.Mesh, read_mesh, skin, write_cache and read_cache.
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <utility>
#include <vector>

#include "bindings.h"
#include "mocap/base/atomic_output.h"
#include "mocap/formats/motion_io.h"
#include "mocap/formats/vertex_cache.h"
#include "mocap/frontend/exit_codes.h"
#include "mocap/frontend/mesh_rig.h"
#include "mocap/retarget/motion_driver.h"
#ifdef MOCAP_HAVE_OPENEXR
#include "mocap/formats/vat.h"
#endif

namespace mocap::python {
namespace {

using frontend::kExitBadInput;
using frontend::kExitOk;
using frontend::kExitUsage;

// A mesh for skinning. An OBJ has no skeleton: its weights are computed on the skeleton of the
// motion that drives it, at each skin() call; every other kind is bound when read.
struct PyMesh {
  std::string path;
  frontend::MeshRigOptions options;
  bool is_obj = false;
  frontend::MeshRig rig;  // for an OBJ: the mesh only (no skeleton, no binding)
};
using MeshHandle = std::shared_ptr<PyMesh>;

void ThrowLoad(int code, const Diagnostics& diagnostics, const std::string& error) {
  if (!error.empty()) {
    // A message without a diagnostic: raise with the file's diagnostics attached as notes.
    ThrowMessage(code, error);
  }
  ThrowDiagnostics(diagnostics, code);
}

MeshHandle ReadMesh(const py::object& path_arg, bool strict, bool include_helpers, const std::string& auto_weights,
                    int auto_influences, const py::object& max_bytes) {
  auto h = std::make_shared<PyMesh>();
  h->path = PathText(path_arg);
  h->options.strict = strict;
  h->options.include_helpers = include_helpers;
  if (auto_weights != "smooth" && auto_weights != "rigid") {
    ThrowMessage(kExitUsage, "auto_weights '" + auto_weights + "' is not smooth or rigid");
  }
  if (auto_influences < 1 || auto_influences > 8) ThrowMessage(kExitUsage, "auto_influences must be in 1..8");
  h->options.auto_weights = auto_weights;
  h->options.auto_influences = auto_influences;
  if (!max_bytes.is_none()) h->options.limits.max_bytes = max_bytes.cast<uint64_t>();
  Diagnostics diagnostics;
  std::string error;
  int code = kExitOk;
  {
    py::gil_scoped_release release;
    if (formats::LowerExtension(h->path) == ".obj") {
      h->is_obj = true;
      auto obj = formats::ReadObj(h->path, h->options.limits.max_bytes);
      diagnostics.Append(obj.diagnostics);
      if (obj.ok()) {
        skin::SkinnedMesh sm;
        sm.mesh = std::move(obj.value->mesh);
        h->rig.meshes.push_back(std::move(sm));
        h->rig.description = "OBJ (automatic " + auto_weights + " weights on the driving motion's skeleton)";
      } else {
        code = frontend::ExitCodeFor(diagnostics);
      }
    } else {
      code = frontend::LoadMeshRig(h->path, h->options, nullptr, h->rig, diagnostics, error);
    }
  }
  if (code != kExitOk) ThrowLoad(code, diagnostics, error);
  EmitWarnings(diagnostics);
  return h;
}

py::array FloatRows(const std::vector<float>& values, size_t width) {
  py::array_t<float> out(std::vector<py::ssize_t>{static_cast<py::ssize_t>(values.size() / width), static_cast<py::ssize_t>(width)});
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}

// `value` as a C-contiguous float32 array of `shape` (converting from another real dtype);
// ValueError naming the expected shape otherwise.
py::array_t<float, py::array::c_style> FloatArray(const py::handle& value, const std::vector<py::ssize_t>& shape,
                                                  const char* name, const char* symbols) {
  py::array raw = py::array::ensure(value);
  std::string expected = std::string(name) + ": expected a float32 array of shape " + symbols;
  if (!raw) throw py::value_error(expected);
  const auto kind = raw.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') throw py::value_error(expected + ", got dtype " + std::string(py::str(raw.dtype())));
  if (raw.ndim() != static_cast<py::ssize_t>(shape.size())) {
    throw py::value_error(expected + ", got " + std::to_string(raw.ndim()) + " dimensions " + std::string(py::str(py::tuple(raw.attr("shape")))));
  }
  for (size_t i = 0; i < shape.size(); ++i) {
    if (shape[i] >= 0 && raw.shape(static_cast<py::ssize_t>(i)) != shape[i]) {
      throw py::value_error(expected + ", got " + std::string(py::str(py::tuple(raw.attr("shape")))));
    }
  }
  return py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(raw);
}

// The times a motion is skinned at: `times`, a uniform `rate` over the clip's duration, or
// the clip's own frames.
std::vector<double> SkinTimes(const Clip& clip, const py::object& times, const py::object& rate) {
  std::vector<double> out;
  if (!times.is_none() && !rate.is_none()) ThrowMessage(kExitUsage, "times and rate exclude each other");
  if (!times.is_none()) {
    py::array raw = py::array::ensure(times);
    if (!raw || raw.ndim() != 1) throw py::value_error("times: expected a 1-D sequence of seconds");
    auto t = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(raw);
    for (py::ssize_t i = 0; i < t.size(); ++i) {
      if (!std::isfinite(t.at(i))) throw py::value_error("times: every time must be finite");
      out.push_back(t.at(i));
    }
    return out;
  }
  if (!rate.is_none()) {
    const double fps = RateFrom(rate).fps();
    if (std::floor(clip.duration_s() * fps + 1e-9) + 1 > 10'000'000) ThrowMessage(kExitUsage, "rate: too many frames");
    return frontend::SkinSampleTimes(clip, fps);
  }
  return frontend::SkinSampleTimes(clip, 0.0);
}

py::object Skin(const MotionHandle& motion_handle, const MeshHandle& mesh, const std::string& method, int influences,
                double blend, const std::string& precision, int threads, const py::object& rate, const py::object& times,
                bool with_normals, const py::object& out_arg, const py::object& progress, bool strict) {
  const std::optional<skin::SkinningMethod> parsed = skin::ParseSkinningMethod(method);
  if (!parsed) ThrowMessage(kExitUsage, "method '" + method + "' is not rigid, lbs, dqs or blend");
  if (influences < 1 || influences > 8) ThrowMessage(kExitUsage, "influences must be in 1..8");
  const std::optional<skin::SkinPrecision> parsed_precision = skin::ParseSkinPrecision(precision);
  if (!parsed_precision) ThrowMessage(kExitUsage, "precision must be auto, float or double");
  Motion motion = motion_handle->motion;
  // An OBJ is bound to the driving motion's skeleton here, the others were bound when read.
  frontend::MeshRig obj_rig;
  const frontend::MeshRig* rig = &mesh->rig;
  if (mesh->is_obj) {
    Diagnostics diagnostics;
    std::string error;
    int code = kExitOk;
    {
      py::gil_scoped_release release;
      code = frontend::LoadMeshRig(mesh->path, mesh->options, &motion.skeleton, obj_rig, diagnostics, error);
    }
    if (code != kExitOk) ThrowLoad(code, diagnostics, error);
    rig = &obj_rig;
  }
  frontend::AlignMotionToRig(motion_handle->path, *rig, motion);
  retarget::MotionDriver driver;
  retarget::DriveReport drive_report;
  Diagnostics drive_diagnostics;
  if (!driver.Init(rig->skeleton, motion, retarget::DriveOptions{}, drive_report, drive_diagnostics)) {
    ThrowDiagnostics(drive_diagnostics, kExitBadInput);
  }
  const std::vector<double> sample_times = SkinTimes(motion.clip, times, rate);

  skin::SkinnerOptions options;
  options.method = *parsed;
  options.max_influences = influences;
  options.blend_dqs_amount = static_cast<float>(std::clamp(blend, 0.0, 1.0));
  options.thread_count = threads;
  options.precision = *parsed_precision;
  std::vector<skin::Skinner> skinners;
  bool has_normals = false;
  std::vector<std::string> notes;
  std::string error;
  if (frontend::MakeSkinners(*rig, options, strict, skinners, has_normals, notes, error) != kExitOk) {
    ThrowMessage(kExitBadInput, error);
  }
  if (with_normals && !has_normals) ThrowMessage(kExitUsage, "normals=True: the mesh has no normals");

  const auto F = static_cast<py::ssize_t>(sample_times.size());
  const auto V = static_cast<py::ssize_t>(rig->vertex_count());
  py::array_t<float> positions;
  if (out_arg.is_none()) {
    positions = py::array_t<float>(std::vector<py::ssize_t>{F, V, 3});
  } else {
    // Written in place: the array must already be what skin() would return.
    py::array raw = py::array::ensure(out_arg);
    const std::string expected = "out: expected a writable C-contiguous float32 array of shape (F, V, 3) = (" +
                                 std::to_string(F) + ", " + std::to_string(V) + ", 3)";
    if (!raw || !py::isinstance<py::array_t<float>>(raw) || raw.ndim() != 3 || raw.shape(0) != F || raw.shape(1) != V ||
        raw.shape(2) != 3 || !(raw.flags() & py::array::c_style) || !raw.writeable()) {
      throw py::value_error(expected + (raw ? ", got " + std::string(py::str(raw.dtype())) + " " +
                                                  std::string(py::str(py::tuple(raw.attr("shape"))))
                                            : std::string()));
    }
    positions = py::reinterpret_borrow<py::array_t<float>>(raw);
  }
  py::array_t<float> normals;
  if (with_normals) normals = py::array_t<float>(std::vector<py::ssize_t>{F, V, 3});
  float* p = positions.mutable_data();
  float* n = with_normals ? normals.mutable_data() : nullptr;
  const size_t frame_floats = static_cast<size_t>(V) * 3;
  const py::ssize_t step = std::max<py::ssize_t>(1, F / 100);
  {
    py::gil_scoped_release release;
    std::vector<Mat4> model;
    for (py::ssize_t f = 0; f < F; ++f) {
      driver.Evaluate(sample_times[static_cast<size_t>(f)], model);
      size_t failed = 0;
      std::span<float> pf(p + static_cast<size_t>(f) * frame_floats, frame_floats);
      std::span<float> nf = n ? std::span<float>(n + static_cast<size_t>(f) * frame_floats, frame_floats) : std::span<float>();
      if (!frontend::SkinAll(skinners, *rig, model, pf, nf, failed)) {
        py::gil_scoped_acquire acquire;
        ThrowMessage(kExitBadInput, "skinning failed on mesh " + std::to_string(failed));
      }
      if (!progress.is_none() && ((f + 1) % step == 0 || f + 1 == F)) {
        py::gil_scoped_acquire acquire;
        progress(f + 1, F);
      }
    }
  }
  if (with_normals) return py::make_tuple(positions, normals);
  return positions;
}

// ---- vertex caches ------------------------------------------------------------------------

void WriteCache(const py::object& path_arg, const py::handle& frames_arg, const py::object& rate_arg,
                const MeshHandle& mesh, const py::object& times_arg, float start_frame, bool half, bool offsets,
                uint32_t max_width) {
  const std::string path = PathText(path_arg);
  const std::string ext = formats::LowerExtension(path);
  const auto frames = FloatArray(frames_arg, {-1, -1, 3}, "frames", "(F, V, 3)");
  const auto F = static_cast<size_t>(frames.shape(0)), V = static_cast<size_t>(frames.shape(1));
  if (F == 0 || V == 0) throw py::value_error("frames: expected at least one frame of at least one vertex");
  if (V > 0xffffffffull) throw py::value_error("frames: too many vertices");
  const double fps = RateFrom(rate_arg).fps();
  std::vector<double> times;
  if (!times_arg.is_none()) {
    auto t = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(times_arg);
    if (!t || t.ndim() != 1 || static_cast<size_t>(t.size()) != F) {
      throw py::value_error("times: expected " + std::to_string(F) + " times (one per frame)");
    }
    times.assign(t.data(), t.data() + F);
  } else {
    for (size_t f = 0; f < F; ++f) times.push_back(static_cast<double>(f) / fps);
  }
  skin::Mesh topology;
  if (mesh) topology = mesh->rig.Combined();
  if (mesh && topology.vertex_count() != V) {
    throw py::value_error("mesh: has " + std::to_string(topology.vertex_count()) + " vertices, frames have " + std::to_string(V));
  }
  if (ext == ".obj" && !mesh) throw py::value_error("mesh: an OBJ sequence needs the mesh whose faces it writes");
  if (ext != ".pc2" && ext != ".mdd" && ext != ".obj" && ext != ".exr") {
    ThrowMessage(kExitUsage, path + ": a vertex cache is .pc2, .mdd, .obj (a sequence) or .exr (a vertex-animation texture)");
  }
  const float* data = frames.data();
  Transactional(false, [&](Diagnostics& d) {
    if (ext == ".exr") {
#ifdef MOCAP_HAVE_OPENEXR
      formats::VertexCache cache;
      cache.vertex_count = static_cast<uint32_t>(V);
      cache.times_s = times;
      cache.positions.assign(data, data + F * V * 3);
      formats::VatOptions vo;
      vo.half = half;
      vo.offsets_from_rest = offsets;
      vo.max_width = max_width;
      vo.fps = fps;
      d.Append(formats::WriteVat(path, cache, topology.positions, vo));
#else
      d.Error(DiagCode::kUnsupported, SourceLocation::File(path), "this build has no OpenEXR (MOCAP_WITH_OPENEXR=OFF)");
#endif
      return;
    }
    topology.positions.resize(V * 3);  // PC2/MDD need only the vertex count
    std::vector<std::vector<float>> rows(F);
    for (size_t f = 0; f < F; ++f) rows[f].assign(data + f * V * 3, data + (f + 1) * V * 3);
    formats::WriteVertexFrames(path, topology, rows, times, start_frame, d);
  });
}

py::tuple ReadCache(const py::object& path_arg, const py::object& rate_arg, const MeshHandle& mesh, int64_t first_frame) {
  const std::string path = PathText(path_arg);
  const std::string ext = formats::LowerExtension(path);
  formats::CacheReadOptions options;
  if (!rate_arg.is_none()) options.fps = RateFrom(rate_arg).fps();
  std::vector<float> rest;
  if (mesh) rest = mesh->rig.Combined().positions;
  ParseResult<formats::VertexCache> cache;
  {
    py::gil_scoped_release release;
    if (ext == ".pc2") {
      cache = formats::ReadPc2(path, options);
    } else if (ext == ".mdd") {
      cache = formats::ReadMdd(path, options);
    } else if (ext == ".obj") {
      cache = formats::ReadObjSequence(path, first_frame, options.fps, options);
    } else if (ext == ".exr") {
#ifdef MOCAP_HAVE_OPENEXR
      cache = formats::ReadVat(path, rest, nullptr, options);
#else
      cache.diagnostics.Error(DiagCode::kUnsupported, SourceLocation::File(path), "this build has no OpenEXR");
#endif
    } else {
      cache.diagnostics.Error(DiagCode::kUnsupported, SourceLocation::File(path),
                              "not a vertex cache (.pc2, .mdd, .obj sequence, .exr)");
    }
  }
  if (!cache.ok()) ThrowDiagnostics(cache.diagnostics, frontend::ExitCodeFor(cache.diagnostics));
  EmitWarnings(cache.diagnostics);
  const auto F = static_cast<py::ssize_t>(cache.value->frame_count()), V = static_cast<py::ssize_t>(cache.value->vertex_count);
  py::array_t<float> frames(std::vector<py::ssize_t>{F, V, 3});
  std::copy(cache.value->positions.begin(), cache.value->positions.end(), frames.mutable_data());
  py::array_t<double> times(std::vector<py::ssize_t>{static_cast<py::ssize_t>(cache.value->times_s.size())});
  std::copy(cache.value->times_s.begin(), cache.value->times_s.end(), times.mutable_data());
  return py::make_tuple(frames, times);
}

}  // namespace

Skeleton TargetSkeleton(const py::object& target, std::string& name) {
  if (py::isinstance<PyMotion>(target)) {
    const auto& m = target.cast<const PyMotion&>();
    name = m.path;
    return m.motion.skeleton;
  }
  if (py::isinstance<PyMesh>(target)) {
    const auto& mesh = target.cast<const PyMesh&>();
    if (mesh.is_obj) ThrowMessage(kExitUsage, "target: an OBJ mesh has no skeleton");
    name = mesh.path;
    return mesh.rig.skeleton;
  }
  name = PathText(target);
  std::error_code ec;
  if (formats::LowerExtension(name) == ".mhskel" || std::filesystem::is_directory(name, ec)) {
    return ReadMesh(target, false, false, "smooth", 4, py::none())->rig.skeleton;
  }
  return ReadMotion(name, ReadArgs{})->motion.skeleton;
}

void BindMesh(py::module_& m) {
  py::class_<PyMesh, MeshHandle>(m, "Mesh", R"doc(
A mesh for skinning (mocapkit.read_mesh): its meshes combined in one vertex order, and the
skeleton they are bound to (None for an OBJ, whose weights are computed on the skeleton of the
motion that drives it). The arrays are copies.
)doc")
      .def_property_readonly("path", [](const PyMesh& h) { return h.path; })
      .def_property_readonly("description", [](const PyMesh& h) { return h.rig.description; })
      .def_property_readonly("vertex_count", [](const PyMesh& h) { return h.rig.vertex_count(); })
      .def_property_readonly("mesh_count", [](const PyMesh& h) { return h.rig.meshes.size(); },
                             "Number of meshes (primitives) combined.")
      .def_property_readonly("vertices", [](const PyMesh& h) { return FloatRows(h.rig.Combined().positions, 3); },
                             "Bind-pose positions (V x 3 float32), in the mesh's file units and axes.")
      .def_property_readonly("normals", [](const PyMesh& h) {
            skin::Mesh c = h.rig.Combined();
            return c.normals.empty() ? py::object(py::none()) : py::object(FloatRows(c.normals, 3));
          }, "Bind-pose normals (V x 3 float32), or None.")
      .def_property_readonly("triangles", [](const PyMesh& h) {
            const skin::Mesh c = h.rig.Combined();
            py::array_t<uint32_t> out(std::vector<py::ssize_t>{static_cast<py::ssize_t>(c.triangle_count()), 3});
            std::copy(c.triangles.begin(), c.triangles.end(), out.mutable_data());
            return out;
          }, "Triangles as vertex indices (T x 3 uint32) into the combined vertices.")
      .def_property_readonly("joint_names", [](const PyMesh& h) {
            return h.is_obj ? py::object(py::none()) : py::cast(h.rig.skeleton.names);
          }, "Names of the skeleton's joints, or None for an OBJ.")
      .def("__repr__", [](const PyMesh& h) {
        return "<mocapkit.Mesh " + std::to_string(h.rig.vertex_count()) + " vertices: " + h.rig.description + ">";
      });

  m.def("read_mesh", &ReadMesh, py::arg("path"), py::kw_only(), py::arg("strict") = false,
        py::arg("include_helpers") = false, py::arg("auto_weights") = "smooth", py::arg("auto_influences") = 4,
        py::arg("max_bytes") = py::none(),
        R"doc(Read a mesh for skinning, as mocap skin --mesh reads it.

path: a MakeHuman folder (base.obj + default.mhskel + default_weights.mhw) or its .mhskel, a
skinned glTF/GLB, an FBX or Collada file with a skinned mesh (through Assimp), or an OBJ (no
skeleton: automatic weights, auto_weights "smooth" with auto_influences joints per vertex or
"rigid", on the driving motion's skeleton at skin time).
include_helpers: MakeHuman: also the helper geometry.)doc");

  m.def("skin", &Skin, py::arg("motion"), py::arg("mesh"), py::kw_only(), py::arg("method") = "lbs",
        py::arg("influences") = 8, py::arg("blend") = 0.5, py::arg("precision") = "auto", py::arg("threads") = 0,
        py::arg("rate") = py::none(), py::arg("times") = py::none(), py::arg("normals") = false,
        py::arg("out") = py::none(), py::arg("progress") = py::none(), py::arg("strict") = false,
        R"doc(Skin a mesh with a motion: the skinned vertices of every frame (F x V x 3 float32).

Joints are matched by name (the retarget library's MotionDriver: directly when the rest poses
agree, else by world rotation deltas); the motion is first converted to the mesh's unit and axes.
method: "lbs" (linear blend), "dqs" (dual quaternion), "blend" (LBS/DQS mix by blend) or "rigid".
influences: joints per vertex kept (1..8). precision: "auto" (the SIMD float kernels on threads
threads, 0 = all cores, on every frame whose float error bound is within 1e-5 of the mesh's
extent, float64 on the others), "float" or "double" (LBS/rigid blended and transformed in
float64, single-threaded).
rate / times: skin at a uniform rate over the clip, or at these times (s); default the clip's frames.
normals: also return the skinned normals: (positions, normals).
out: a C-contiguous float32 array of shape (F, V, 3) written in place and returned (no copy); the
    returned array is otherwise allocated once and written by the skinning kernels directly.
progress: called as progress(frames_done, frame_count) about every 1% of the frames.
The GIL is released while skinning: several threads can skin at once.)doc");

  m.def("write_cache", &WriteCache, py::arg("path"), py::arg("frames"), py::arg("rate") = 30, py::kw_only(),
        py::arg("mesh") = py::none(), py::arg("times") = py::none(), py::arg("start_frame") = 0.0f,
        py::arg("half") = false, py::arg("offsets") = false, py::arg("max_width") = 4096,
        R"doc(Write per-frame vertices (F x V x 3) as a vertex cache, all-or-nothing.

.pc2 (start_frame, one sample per frame), .mdd (times, default f / rate), .obj (an OBJ sequence
"name_%04d.obj" or "name.obj" numbered: needs mesh= for the faces) or .exr (an OpenEXR vertex-
animation texture with its JSON sidecar; half: 16-bit texels; offsets: store p - rest, rest from
mesh=; max_width texels per row). rate: int, float, Fraction or "30000/1001".)doc");

  m.def("read_cache", &ReadCache, py::arg("path"), py::kw_only(), py::arg("rate") = py::none(),
        py::arg("mesh") = py::none(), py::arg("first_frame") = 0,
        R"doc(Read a vertex cache: (frames F x V x 3 float32, times F float64 in seconds).

.pc2 (rate converts its frame numbers to seconds), .mdd, .obj sequence (first_frame, rate) or .exr
(with its sidecar; mesh= gives the rest positions of an offsets texture).)doc");
}

}  // namespace mocap::python
