// SPDX-License-Identifier: MIT
// mocapkit.Motion, read, write, resample, retarget and diff.
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>
#include <vector>

#include "bindings.h"
#include "mocap/base/atomic_output.h"
#include "mocap/base/file_io.h"
#include "mocap/formats/gltf.h"
#include "mocap/formats/motion_io.h"
#include "mocap/frontend/coordinates.h"
#include "mocap/frontend/diff_report.h"
#include "mocap/frontend/exit_codes.h"
#include "mocap/frontend/mesh_rig.h"
#include "mocap/retarget/joint_map.h"
#include "mocap/retarget/retarget_job.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skeleton/resample.h"

namespace mocap::python {

MotionHandle ReadMotion(const std::string& path, const ReadArgs& args);

namespace {

static_assert(sizeof(Quat) == 4 * sizeof(double), "quaternions are stored as 4 packed doubles (x y z w)");
static_assert(sizeof(Vec3) == 3 * sizeof(double), "vectors are stored as 3 packed doubles");

using frontend::kExitBadInput;
using frontend::kExitOk;
using frontend::kExitUsage;

// Arguments that are not given (None) leave the C++ default.
template <typename T>
std::optional<T> Opt(const py::object& value) {
  if (value.is_none()) return std::nullopt;
  return value.cast<T>();
}

std::string ShapeText(const std::vector<py::ssize_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (shape.size() == 1 ? ",)" : ")");
}

// `value` as a C-contiguous float64 array of exactly `shape`; ValueError naming the expected
// shape (with `symbols`, such as "(F, J, 4)") otherwise.
py::array_t<double, py::array::c_style> DoubleArray(const py::handle& value, const std::vector<py::ssize_t>& shape,
                                                     const char* name, const char* symbols) {
  py::array raw = py::array::ensure(value);
  if (!raw) throw py::value_error(std::string(name) + ": expected an array of shape " + symbols + " = " + ShapeText(shape));
  const auto kind = raw.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw py::value_error(std::string(name) + ": expected a real array of shape " + symbols + " = " + ShapeText(shape) +
                          ", got dtype " + std::string(py::str(raw.dtype())));
  }
  std::vector<py::ssize_t> got(raw.shape(), raw.shape() + raw.ndim());
  if (got != shape) {
    throw py::value_error(std::string(name) + ": expected shape " + symbols + " = " + ShapeText(shape) + ", got " +
                          ShapeText(got));
  }
  return py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(raw);
}

// A view of `count` records of `width` doubles each, `stride` bytes apart, owned by `owner`.
py::array View(double* data, std::vector<py::ssize_t> shape, std::vector<py::ssize_t> strides, const py::handle& owner) {
  size_t n = 1;
  for (py::ssize_t s : shape) n *= static_cast<size_t>(s);
  if (n == 0) return py::array_t<double>(shape);  // no storage to point at
  return py::array_t<double>(shape, strides, data, owner);
}

py::object RateObject(const FrameRate& rate) {
  py::object fraction = py::module_::import("fractions").attr("Fraction");
  if (rate.is_rational()) return fraction(rate.num, rate.den);
  return fraction(rate.fps_value);
}

// The Python motion object of `handle` (the owner of views into it).
py::object Owner(const MotionHandle& handle) { return py::cast(handle); }

// ---- Forward kinematics -------------------------------------------------------------------

std::vector<int64_t> FrameList(const py::object& frames, int64_t frame_count) {
  std::vector<int64_t> out;
  if (frames.is_none()) {
    for (int64_t f = 0; f < frame_count; ++f) out.push_back(f);
    return out;
  }
  if (py::isinstance<py::slice>(frames)) {
    size_t start = 0, stop = 0, step = 0, length = 0;
    if (!frames.cast<py::slice>().compute(static_cast<size_t>(frame_count), &start, &stop, &step, &length)) {
      throw py::error_already_set();
    }
    for (size_t i = 0; i < length; ++i) out.push_back(static_cast<int64_t>(start + i * step));
    return out;
  }
  py::array_t<int64_t, py::array::c_style | py::array::forcecast> list =
      py::isinstance<py::int_>(frames) ? py::array_t<int64_t>(std::vector<py::ssize_t>{1}) : py::array_t<int64_t>();
  if (py::isinstance<py::int_>(frames)) {
    list.mutable_at(0) = frames.cast<int64_t>();
  } else {
    py::array raw = py::array::ensure(frames);
    if (!raw || raw.ndim() != 1 || (raw.size() > 0 && raw.dtype().kind() != 'i' && raw.dtype().kind() != 'u')) {
      throw py::value_error("frames: expected None, a slice, an int or a 1-D sequence of frame indices");
    }
    list = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(raw);
  }
  for (py::ssize_t i = 0; i < list.size(); ++i) {
    int64_t f = list.at(i);
    if (f < 0) f += frame_count;
    if (f < 0 || f >= frame_count) {
      throw py::index_error("frames: frame " + std::to_string(list.at(i)) + " is outside 0.." +
                            std::to_string(frame_count - 1));
    }
    out.push_back(f);
  }
  return out;
}

py::array Fk(const MotionHandle& h, const py::object& frames_arg, bool end_sites, bool matrices) {
  const Motion& m = h->motion;
  const std::vector<int64_t> frames = FrameList(frames_arg, m.clip.frame_count);
  const auto J = static_cast<py::ssize_t>(m.skeleton.joint_count());
  const auto E = end_sites ? static_cast<py::ssize_t>(m.skeleton.end_sites.size()) : 0;
  const auto F = static_cast<py::ssize_t>(frames.size());
  std::vector<py::ssize_t> shape = {F, J + E, 3};
  if (matrices) shape = {F, J + E, 4, 4};
  py::array_t<double> out(shape);
  double* o = out.mutable_data();
  {
    py::gil_scoped_release release;
    std::vector<Transform> local(static_cast<size_t>(J));
    std::vector<Mat4> model(static_cast<size_t>(J));
    const size_t per_point = matrices ? 16 : 3;
    for (py::ssize_t i = 0; i < F; ++i) {
      for (py::ssize_t j = 0; j < J; ++j) local[static_cast<size_t>(j)] = m.clip.Local(frames[static_cast<size_t>(i)], static_cast<int32_t>(j));
      LocalToModelJob job{m.skeleton.parents, local, model};
      job.Run();
      double* row = o + static_cast<size_t>(i) * static_cast<size_t>(J + E) * per_point;
      const auto Put = [&](size_t point, const Mat4& x) {
        double* p = row + point * per_point;
        if (matrices) {
          for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c) p[r * 4 + c] = x(r, c);
        } else {
          p[0] = x(0, 3), p[1] = x(1, 3), p[2] = x(2, 3);
        }
      };
      for (py::ssize_t j = 0; j < J; ++j) Put(static_cast<size_t>(j), model[static_cast<size_t>(j)]);
      for (py::ssize_t e = 0; e < E; ++e) {
        const EndSite& site = m.skeleton.end_sites[static_cast<size_t>(e)];
        Mat4 x = model[static_cast<size_t>(site.parent)];
        x.topRightCorner<3, 1>() = (x * site.offset.homogeneous()).head<3>();
        Put(static_cast<size_t>(J + e), x);
      }
    }
  }
  return out;
}

void WriteMotion(const MotionHandle& h, const py::object& path_arg, bool strict, const py::object& rotation_order,
                 const py::object& skeleton_path, const py::object& units, const py::object& up,
                 const py::object& forward, const py::object& handedness, bool skin, bool keep_units_node,
                 const py::object& fbx_version, bool fbx_ascii) {
  const std::string path = PathText(path_arg);
  const formats::FileFormat format = formats::FormatFromPath(path);
  if (format == formats::FileFormat::kUnknown) ThrowMessage(kExitUsage, path + ": unknown output extension");
  if (const char* why = formats::WhyNotWritten(format)) ThrowMessage(kExitUsage, path + ": " + why);
  formats::SaveOptions save;
  save.strict = strict;
  if (!rotation_order.is_none()) {
    const std::string order = py::str(rotation_order);
    if (order == "auto") {
      save.rotation_order_auto = true;
    } else if (auto o = ParseEulerOrder(order)) {
      save.rotation_order = *o;
    } else {
      ThrowMessage(kExitUsage, "rotation_order '" + order + "' is not one of XYZ, XZY, YXZ, YZX, ZXY, ZYX or auto");
    }
  }
  if (!skeleton_path.is_none()) save.skeleton_out_path = PathText(skeleton_path);
  save.gltf_skin = skin;
  save.keep_units_node = keep_units_node;
  if (!fbx_version.is_none()) {
    save.fbx_version = fbx_version.cast<uint32_t>();
    if (*save.fbx_version != 7400 && *save.fbx_version != 7500) {
      ThrowMessage(kExitUsage, "fbx_version " + std::to_string(*save.fbx_version) + " is not 7400 or 7500");
    }
  }
  save.fbx_ascii = fbx_ascii;
  save.source = h->has_source ? &h->source : nullptr;
  save.source_path = h->path;
  save.options_text = "mocapkit.write";
  frontend::CoordinateTexts texts;
  if (!units.is_none()) texts.units = py::str(units);
  if (!up.is_none()) texts.up = py::str(up);
  if (!forward.is_none()) texts.forward = py::str(forward);
  if (!handedness.is_none()) texts.handedness = py::str(handedness);
  Motion motion = h->motion;
  Diagnostics coordinate_notes;
  frontend::CoordinateReport report;
  std::string error;
  if (!frontend::ApplyOutputCoordinates(texts, format, path, motion, report, coordinate_notes, error)) {
    ThrowMessage(kExitUsage, error);
  }
  Transactional(strict, [&](Diagnostics& d) {
    d.Append(coordinate_notes);
    d.Append(formats::SaveMotion(path, motion, save));
  });
}

// ---- resample / retarget / diff -----------------------------------------------------------

MotionHandle Derived(const MotionHandle& from, Motion motion, bool same_skeleton) {
  auto h = std::make_shared<PyMotion>();
  h->motion = std::move(motion);
  if (same_skeleton) {
    h->source = from->source;
    h->has_source = from->has_source;
  }
  return h;
}

MotionHandle Resample(const MotionHandle& h, const py::handle& rate_arg, const std::string& method,
                      const py::object& translation, bool filter) {
  const FrameRate rate = RateFrom(rate_arg);
  ResampleOptions options;
  options.filter = filter;
  if (method == "slerp") {
    options.rotation = RotationInterp::kSlerp;
    options.translation = TranslationInterp::kLinear;
  } else if (method == "cubic") {
    options.rotation = RotationInterp::kCubic;
    options.translation = TranslationInterp::kCubic;
  } else if (method == "nearest") {
    options.rotation = RotationInterp::kNearest;
    options.translation = TranslationInterp::kNearest;
  } else {
    ThrowMessage(kExitUsage, "method '" + method + "' is not slerp, cubic or nearest");
  }
  if (!translation.is_none()) {
    const std::string t = py::str(translation);
    if (t == "linear") {
      options.translation = TranslationInterp::kLinear;
    } else if (t == "cubic") {
      options.translation = TranslationInterp::kCubic;
    } else if (t == "nearest") {
      options.translation = TranslationInterp::kNearest;
    } else {
      ThrowMessage(kExitUsage, "translation '" + t + "' is not linear, cubic or nearest");
    }
  }
  Clip clip;
  {
    py::gil_scoped_release release;
    clip = ResampleClip(h->motion.clip, rate, options);
  }
  return Derived(h, Motion{h->motion.skeleton, std::move(clip)}, true);
}

// A JSON map given as a path, or as a dict (serialized by Python's json module).
std::optional<std::string> MapText(const py::object& map, std::string& name) {
  if (map.is_none()) return std::nullopt;
  if (py::isinstance<py::dict>(map)) {
    name = "<map>";
    return py::module_::import("json").attr("dumps")(map).cast<std::string>();
  }
  name = PathText(map);
  Diagnostics d;
  std::optional<std::string> text = ReadFileBytes(name, 64ull << 20, d);
  if (!text) ThrowDiagnostics(d, frontend::ExitCodeFor(d));
  return text;
}

MotionHandle Retarget(const MotionHandle& h, const py::object& target, const py::object& map, const std::string& root_scale,
                      const std::string& feet, const std::string& preset) {
  retarget::RetargetOptions options;
  if (root_scale == "auto") {
    options.root_scale.mode = retarget::RootScale::Mode::kAuto;
  } else if (root_scale == "none") {
    options.root_scale.mode = retarget::RootScale::Mode::kNone;
  } else {
    char* end = nullptr;
    const double f = std::strtod(root_scale.c_str(), &end);
    if (end == root_scale.c_str() || *end != '\0' || !(f > 0) || !std::isfinite(f)) {
      ThrowMessage(kExitUsage, "root_scale '" + root_scale + "' is not auto, none or a positive number");
    }
    options.root_scale.mode = retarget::RootScale::Mode::kFactor;
    options.root_scale.factor = f;
  }
  if (feet == "lock") {
    options.feet = retarget::FeetMode::kLock;
  } else if (feet != "none") {
    ThrowMessage(kExitUsage, "feet '" + feet + "' is not lock or none");
  }
  retarget::JointMapOptions map_options;
  if (preset == "none") {
    map_options.characterize.use_presets = false;
  } else if (preset != "auto") {
    ThrowMessage(kExitUsage, "preset '" + preset + "' is not auto (the best-fitting built-in preset) or none");
  }
  std::string map_name;
  std::optional<retarget::UserMap> user;
  if (std::optional<std::string> text = MapText(map, map_name)) {
    Diagnostics d;
    user = retarget::ParseUserMap(*text, map_name, d);
    if (!user) ThrowDiagnostics(d, kExitBadInput);
    map_options.user = &*user;
  }
  std::string target_name;
  const Skeleton skeleton = TargetSkeleton(target, target_name);
  retarget::RetargetOutcome outcome;
  {
    py::gil_scoped_release release;
    outcome = retarget::RetargetMotion(h->motion, skeleton, map_options, options);
  }
  // The retarget library's diagnostics have no location: the map's file, else the target's.
  Diagnostics located;
  for (Diagnostic d : outcome.diagnostics.items()) {
    d.where = SourceLocation::File(map_name.empty() ? target_name : map_name);
    located.Report(std::move(d));
  }
  if (!outcome.ok()) ThrowDiagnostics(located, kExitBadInput);
  EmitWarnings(located);
  std::string report = retarget::RetargetReportJson(outcome, feet);
  MotionHandle out = Derived(h, std::move(outcome.motion), false);
  out->report_json = std::move(report);
  return out;
}

MotionHandle MotionOrRead(const py::object& value) {
  if (py::isinstance<PyMotion>(value)) return value.cast<MotionHandle>();
  return ReadMotion(PathText(value), ReadArgs{});
}

py::object Diff(const py::object& a_arg, const py::object& b_arg, const py::object& joint_map, const py::object& tolerance,
                double rotation_tolerance, const py::object& vv_tolerance, const py::object& shell, const py::object& units) {
  const MotionHandle a = MotionOrRead(a_arg), b = MotionOrRead(b_arg);
  frontend::DiffRequest request;
  if (auto v = Opt<double>(tolerance)) request.tolerance = *v;
  request.rotation_tolerance = rotation_tolerance;
  if (auto v = Opt<double>(vv_tolerance)) request.vv_tolerance = *v;
  if (auto v = Opt<double>(shell)) request.options.shell_distance = *v;
  if (!units.is_none()) request.out_units = py::str(units);
  if (py::isinstance<py::dict>(joint_map)) {
    for (auto [key, value] : joint_map.cast<py::dict>()) {
      request.options.joint_map.emplace_back(py::str(key), py::str(value));
    }
  } else if (!joint_map.is_none()) {
    std::string name;
    const std::optional<std::string> text = MapText(joint_map, name);
    Diagnostics d;
    auto pairs = retarget::ParseNamePairs(*text, name, d);
    if (!pairs) ThrowDiagnostics(d, kExitBadInput);
    EmitWarnings(d);
    request.options.joint_map = std::move(*pairs);
  }
  frontend::DiffOutcome outcome;
  std::string error;
  bool compared = false;
  {
    py::gil_scoped_release release;
    compared = frontend::DiffInCommonCoordinates(a->motion, b->motion, request, outcome, error);
  }
  if (!compared) ThrowMessage(kExitUsage, error);
  const std::string a_name = a->path.empty() ? "A" : a->path, b_name = b->path.empty() ? "B" : b->path;
  const std::string text = frontend::DiffJson(a_name, b_name, request, outcome).dump();
  py::object result = py::module_::import("mocapkit._results").attr("DiffResult")(py::module_::import("json").attr("loads")(text));
  result.attr("notes") = outcome.notes;
  return result;
}

// ---- Motion properties --------------------------------------------------------------------

py::array RestOffsets(const Skeleton& s) {
  py::array_t<double> out(std::vector<py::ssize_t>{s.joint_count(), 3});
  auto o = out.mutable_unchecked<2>();
  for (int32_t j = 0; j < s.joint_count(); ++j)
    for (int k = 0; k < 3; ++k) o(j, k) = s.rest_local[static_cast<size_t>(j)].translation[k];
  return out;
}

py::array RestRotations(const Skeleton& s) {
  py::array_t<double> out(std::vector<py::ssize_t>{s.joint_count(), 4});
  auto o = out.mutable_unchecked<2>();
  for (int32_t j = 0; j < s.joint_count(); ++j)
    for (int k = 0; k < 4; ++k) o(j, k) = s.rest_local[static_cast<size_t>(j)].rotation.coeffs()[k];
  return out;
}

py::dict Coordinates(const CoordinateSystem& c) {
  py::dict d;
  d["meters_per_unit"] = c.unit_known() ? py::object(py::float_(c.meters_per_unit)) : py::object(py::none());
  d["unit"] = c.unit_known() ? py::object(py::str(UnitName(c.meters_per_unit))) : py::object(py::none());
  d["unit_origin"] = OriginName(c.unit_origin);
  d["up"] = AxisName(c.axes.up);
  d["forward"] = AxisName(c.axes.forward);
  d["handedness"] = c.axes.handedness == Handedness::kRight ? "right" : "left";
  d["axes_origin"] = OriginName(c.axes_origin);
  return d;
}

void SetRotations(const MotionHandle& h, const py::handle& value) {
  Clip& c = h->motion.clip;
  const auto a = DoubleArray(value, {c.frame_count, c.joint_count, 4}, "local_rotations", "(F, J, 4)");
  if (a.size() > 0) std::memcpy(static_cast<void*>(c.rotations.data()), a.data(), static_cast<size_t>(a.size()) * sizeof(double));
}

void SetTranslations(const MotionHandle& h, const py::handle& value) {
  Clip& c = h->motion.clip;
  const auto a = DoubleArray(value, {c.frame_count, c.joint_count, 3}, "local_translations", "(F, J, 3)");
  c.TrackAllTranslations();
  if (a.size() > 0) std::memcpy(static_cast<void*>(c.translation_keys.data()), a.data(), static_cast<size_t>(a.size()) * sizeof(double));
  std::fill(c.translation_animated.begin(), c.translation_animated.end(), uint8_t{1});
}

void SetRootTranslations(const MotionHandle& h, const py::handle& value) {
  Clip& c = h->motion.clip;
  if (c.joint_count == 0) throw py::value_error("root_translations: the skeleton has no joint");
  const auto a = DoubleArray(value, {c.frame_count, 3}, "root_translations", "(F, 3)");
  auto v = a.unchecked<2>();
  c.TrackAllTranslations();
  for (int64_t f = 0; f < c.frame_count; ++f) c.translation_key(f, 0) = Vec3(v(f, 0), v(f, 1), v(f, 2));
  c.translation_animated[0] = 1;
}

}  // namespace

FrameRate RateFrom(const py::handle& rate) {
  if (py::isinstance<py::str>(rate)) {
    const std::string text = rate.cast<std::string>();
    if (auto r = ParseFrameRate(text)) return *r;
    ThrowMessage(kExitUsage, "rate '" + text + "' is not a frame rate (examples: 30, 29.97, \"30000/1001\")");
  }
  if (py::hasattr(rate, "numerator") && py::hasattr(rate, "denominator") && !py::isinstance<py::float_>(rate)) {
    const auto num = rate.attr("numerator").cast<int64_t>(), den = rate.attr("denominator").cast<int64_t>();
    if (num > 0 && den > 0) return FrameRate::Rational(num, den);
  } else {
    const double fps = rate.cast<double>();
    if (std::isfinite(fps) && fps > 0) return FrameRate::FromFps(fps);
  }
  ThrowMessage(kExitUsage, "rate " + std::string(py::repr(rate)) + " is not a positive frame rate");
}

// ---- read -------------------------------------------------------------------------

ReadArgs MakeReadArgs(const py::object& skeleton, const py::object& animation, const py::object& fps,
                      const py::object& sample_rate, bool strict, const py::object& units, const py::object& up,
                      const py::object& forward, const py::object& handedness, const py::object& max_bytes,
                      const py::object& max_joints, const py::object& max_frames, const py::object& max_depth) {
  ReadArgs a;
  a.options.strict = strict;
  if (!skeleton.is_none()) a.options.skeleton_path = PathText(skeleton);
  if (!animation.is_none()) a.options.animation = py::str(animation);
  if (!fps.is_none()) a.options.fps = a.options.sample_rate = RateFrom(fps);
  if (!sample_rate.is_none()) a.options.sample_rate = RateFrom(sample_rate);
  if (auto v = Opt<uint64_t>(max_bytes)) a.options.limits.max_bytes = *v;
  if (auto v = Opt<uint32_t>(max_joints)) a.options.limits.max_joints = *v;
  if (auto v = Opt<uint64_t>(max_frames)) a.options.limits.max_frames = *v;
  if (auto v = Opt<uint32_t>(max_depth)) a.options.limits.max_depth = *v;
  if (!units.is_none()) a.coordinates.units = py::str(units);
  if (!up.is_none()) a.coordinates.up = py::str(up);
  if (!forward.is_none()) a.coordinates.forward = py::str(forward);
  if (!handedness.is_none()) a.coordinates.handedness = py::str(handedness);
  return a;
}

MotionHandle ReadMotion(const std::string& path, const ReadArgs& args) {
  frontend::LoadOutcome outcome;
  {
    py::gil_scoped_release release;
    outcome = frontend::LoadMotionWithCoordinates(path, args.options, args.coordinates);
  }
  if (outcome.exit_code == kExitUsage && !outcome.usage_error.empty()) ThrowMessage(kExitUsage, outcome.usage_error);
  if (!outcome.loaded) ThrowDiagnostics(outcome.diagnostics, outcome.exit_code ? outcome.exit_code : kExitBadInput);
  EmitWarnings(outcome.diagnostics);
  auto h = std::make_shared<PyMotion>();
  h->motion = std::move(outcome.loaded->motion);
  h->source = std::move(outcome.loaded->source);
  h->has_source = true;
  h->path = path;
  return h;
}

void BindMotion(py::module_& m) {
  py::class_<PyMotion, MotionHandle> motion(m, "Motion", R"doc(
A skeleton with one uniformly sampled clip: what a motion file holds after canonical conversion.

Joints are local frames, parents before children. ``local_rotations`` (F x J x 4, x y z w),
``local_translations`` (F x J x 3) and ``root_translations`` (F x 3, joint 0) are writable
views into the motion, not copies: changing them changes what ``fk`` and ``write`` see. Their
shapes are fixed; assigning an array of another shape raises ValueError.
)doc");
  motion
      .def_property_readonly("joint_names", [](const PyMotion& p) { return p.motion.skeleton.names; },
                             "Joint names, in joint order (list of str).")
      .def_property_readonly("parents", [](const PyMotion& p) {
            py::array_t<int32_t> out(std::vector<py::ssize_t>{p.motion.skeleton.joint_count()});
            std::copy(p.motion.skeleton.parents.begin(), p.motion.skeleton.parents.end(), out.mutable_data());
            return out;
          }, "Parent index of every joint, -1 for a root (int32, J). A copy.")
      .def_property_readonly("rest_offsets", [](const PyMotion& p) { return RestOffsets(p.motion.skeleton); },
                             "Rest translation of every joint in its parent's frame (J x 3, file units). A copy.")
      .def_property_readonly("rest_rotations", [](const PyMotion& p) { return RestRotations(p.motion.skeleton); },
                             "Rest rotation of every joint in its parent's frame (J x 4, x y z w). A copy.")
      .def_property_readonly("end_sites", [](const PyMotion& p) {
            py::list out;
            for (const EndSite& e : p.motion.skeleton.end_sites) {
              out.append(py::make_tuple(e.parent, py::make_tuple(e.offset.x(), e.offset.y(), e.offset.z()), e.name));
            }
            return out;
          }, "End sites (tips without a frame) as (parent joint, (x, y, z) offset in its frame, name).")
      .def_property_readonly("frame_count", [](const PyMotion& p) { return p.motion.clip.frame_count; },
                             "Number of frames F.")
      .def_property_readonly("joint_count", [](const PyMotion& p) { return p.motion.skeleton.joint_count(); },
                             "Number of joints J.")
      .def_property_readonly("rate", [](const PyMotion& p) { return RateObject(p.motion.clip.rate); },
                             "Frame rate as a fractions.Fraction (exact for rational rates: 30000/1001).")
      .def_property_readonly("frame_time", [](const PyMotion& p) { return p.motion.clip.frame_time_s; },
                             "Seconds between frames, exactly as the source gave it.")
      .def_property_readonly("start_time", [](const PyMotion& p) { return p.motion.clip.start_time_s; },
                             "Time of frame 0 in seconds.")
      .def_property_readonly("duration", [](const PyMotion& p) { return p.motion.clip.duration_s(); },
                             "(F - 1) x frame_time, in seconds.")
      .def_property_readonly("coordinates", [](const PyMotion& p) { return Coordinates(p.motion.skeleton.coords); },
                             "Unit and axes of every length and direction, and where each came from "
                             "(declared, option, inferred or unknown).")
      .def_property_readonly("path", [](const PyMotion& p) { return p.path.empty() ? py::object(py::none()) : py::object(py::str(p.path)); },
                             "The file the motion was read from, or None.")
      .def_property_readonly("source_format", [](const PyMotion& p) {
            return p.has_source ? py::object(py::str(formats::FormatName(p.source.format))) : py::object(py::none());
          }, "The format of the file it was read from, or None.")
      .def_property_readonly("source_nodes", [](const PyMotion& p) {
            const auto* gltf = dynamic_cast<const formats::GltfMotionSource*>(p.source.format_source.get());
            return gltf && p.has_source ? py::cast(gltf->node_of_joint) : py::object(py::none());
          }, "For a motion read from glTF: the glTF node index of every joint; else None.")
      .def_property_readonly("animations", [](const PyMotion& p) { return p.source.animations; },
                             "Names of every animation (take) in the source file (glTF, FBX).")
      .def_property_readonly("report", [](const PyMotion& p) {
            if (!p.report_json) return py::object(py::none());
            return py::module_::import("json").attr("loads")(*p.report_json);
          }, "For a motion made by retarget: the mapping and quality report (as mocap retarget --report); else None.")
      .def_property("local_rotations",
          [](const MotionHandle& h) {
            Clip& c = h->motion.clip;
            return View(reinterpret_cast<double*>(c.rotations.data()), {c.frame_count, c.joint_count, 4},
                        {static_cast<py::ssize_t>(c.joint_count) * 32, 32, 8}, Owner(h));
          },
          &SetRotations, "Local rotation of every joint and frame (F x J x 4 float64, x y z w): a writable view.")
      .def_property("local_translations",
          [](const MotionHandle& h) {
            Clip& c = h->motion.clip;
            c.TrackAllTranslations();  // a reader keeps tracks for the animated joints only
            return View(reinterpret_cast<double*>(c.translation_keys.data()), {c.frame_count, c.joint_count, 3},
                        {static_cast<py::ssize_t>(c.joint_count) * 24, 24, 8}, Owner(h));
          },
          &SetTranslations, "Local translation of every joint and frame (F x J x 3 float64): a writable view. "
                            "A file's motion keeps a track only for the joints it translates; reading this stores "
                            "one for every joint (the others at their offsets). Assigning it marks every joint's "
                            "translation as animated.")
      .def_property("root_translations",
          [](const MotionHandle& h) {
            Clip& c = h->motion.clip;
            if (c.joint_count == 0) return py::array(py::array_t<double>(std::vector<py::ssize_t>{0, 3}));
            c.TrackAllTranslations();
            return View(reinterpret_cast<double*>(c.translation_keys.data()), {c.frame_count, 3},
                        {static_cast<py::ssize_t>(c.joint_count) * 24, 8}, Owner(h));
          },
          &SetRootTranslations, "Translation of joint 0 (the root) at every frame (F x 3 float64): a writable view "
                                "into local_translations.")
      .def("fk", &Fk, py::arg("frames") = py::none(), py::arg("end_sites") = false, py::arg("matrices") = false,
           R"doc(World (model-space) forward kinematics: F_j = R_0 T_0 ... R_j T_j.

frames: None (every frame), an int, a slice or a sequence of frame indices (negative counts from the end).
end_sites: also the end-site tips, after the joints (in Motion.end_sites order).
matrices: 4 x 4 model matrices (row-major, translation in the last column) instead of positions.

Returns float64 (len(frames), J [+ E], 3), or (len(frames), J [+ E], 4, 4). The GIL is released.)doc")
      .def("copy", [](const PyMotion& p) { return std::make_shared<PyMotion>(p); }, "A deep copy.")
      .def("__repr__", [](const PyMotion& p) {
        return "<mocapkit.Motion " + std::to_string(p.motion.skeleton.joint_count()) + " joints, " +
               std::to_string(p.motion.clip.frame_count) + " frames at " + p.motion.clip.rate.ToString() + " fps" +
               (p.path.empty() ? std::string() : " from '" + p.path + "'") + ">";
      });

  m.def("read", [](const py::object& path, const py::object& skeleton, const py::object& animation, const py::object& fps,
                   const py::object& sample_rate, bool strict, const py::object& units, const py::object& up,
                   const py::object& forward, const py::object& handedness, const py::object& max_bytes,
                   const py::object& max_joints, const py::object& max_frames, const py::object& max_depth) {
          return ReadMotion(PathText(path), MakeReadArgs(skeleton, animation, fps, sample_rate, strict, units, up, forward,
                                                         handedness, max_bytes, max_joints, max_frames, max_depth));
        },
        py::arg("path"), py::kw_only(), py::arg("skeleton") = py::none(), py::arg("animation") = py::none(),
        py::arg("fps") = py::none(), py::arg("sample_rate") = py::none(), py::arg("strict") = false,
        py::arg("units") = py::none(), py::arg("up") = py::none(), py::arg("forward") = py::none(),
        py::arg("handedness") = py::none(), py::arg("max_bytes") = py::none(), py::arg("max_joints") = py::none(),
        py::arg("max_frames") = py::none(), py::arg("max_depth") = py::none(),
        R"doc(Read a motion file: BVH, ASF/AMC, glTF/GLB, FBX or Collada (by extension).

skeleton: the ASF of an AMC (default: the ASF in the AMC's folder that fits).
animation: glTF/FBX animation (take) by index or name (default: the first).
fps: the frame rate of a file without timing (AMC, default 120) and the sampling rate of keyed
    animations (glTF, FBX); sample_rate sets only the latter. An int, float, Fraction or "30000/1001".
strict: warnings are errors. units ("m", "cm", "mm", "in", "ft", a number of metres, or "auto"),
    up / forward ("x", "-z", ...) and handedness ("right", "left"): the file's coordinates when it
    declares none, or overriding its declaration, as the CLI's --units/--up/--forward/--handedness.
max_bytes, max_joints, max_frames, max_depth: the input limits (as --max-bytes, ...).

Raises mocapkit.InputError (malformed file, over a limit), FileError (cannot be read) or UsageError
(a bad option), with the code and location the CLI prints. Warnings go through the warnings
module as mocapkit.MocapWarning. The GIL is released while reading.)doc");

  m.def("write", &WriteMotion, py::arg("motion"), py::arg("path"), py::kw_only(), py::arg("strict") = false,
        py::arg("rotation_order") = py::none(), py::arg("skeleton_path") = py::none(), py::arg("units") = py::none(),
        py::arg("up") = py::none(), py::arg("forward") = py::none(), py::arg("handedness") = py::none(),
        py::arg("skin") = true, py::arg("keep_units_node") = false, py::arg("fbx_version") = py::none(),
        py::arg("fbx_ascii") = false,
        R"doc(Write a motion: .bvh, .amc (with its .asf), .gltf (+ .bin), .glb, .fbx or .dae.

The output is all-or-nothing: every file is written to a temporary name and renamed into place
only when the whole write succeeded; an existing output is left untouched on failure.
rotation_order: the Euler order of BVH/AMC output ("XYZ", ..., or "auto": per joint the order
    farthest from gimbal lock); default: the source's orders where known.
skeleton_path: the ASF written beside an AMC (default: same stem).
units, up, forward, handedness: the coordinates of BVH/ASF/AMC (and the unit of FBX) output, as
    --out-units/--out-up/...; glTF and Collada are always metres, +y up.
skin: glTF: also write the joints as a skin. keep_units_node: glTF: a root node converts units.
fbx_version: 7400 or 7500. fbx_ascii: ASCII FBX.
strict: a lossy conversion raises mocapkit.ValidationError and writes nothing.)doc");

  m.def("resample", &Resample, py::arg("motion"), py::arg("rate"), py::kw_only(), py::arg("method") = "slerp",
        py::arg("translation") = py::none(), py::arg("filter") = true,
        R"doc(Resample a motion to another frame rate over its whole duration (a new Motion).

rate: int, float, Fraction or "30000/1001" (rational rates stay exact).
method: rotations "slerp" (default), "cubic" (squad) or "nearest"; translations follow it (linear,
    cubic, nearest) unless translation= says otherwise.
filter: low-pass filter before downsampling (a Gaussian, see README "Resampling").
Frames at times that coincide with source frames reproduce them bit for bit. The GIL is released.)doc");

  m.def("retarget", &Retarget, py::arg("motion"), py::arg("target"), py::kw_only(), py::arg("map") = py::none(),
        py::arg("root_scale") = "auto", py::arg("feet") = "none", py::arg("preset") = "auto",
        R"doc(Move a motion onto another skeleton (names, proportions and rest poses may differ).

target: a Motion, a Mesh (read_mesh), or a path to a motion file or a MakeHuman .mhskel / folder.
map: a joint map (a dict, or the path of a JSON file) as mocap retarget --map.
root_scale: "auto" (leg length ratio), "none" (units only) or a factor as text ("1.25").
feet: "lock" pins the feet during contacts with two-bone IK; "none".
preset: "auto" uses the best-fitting built-in humanoid preset on each side; "none" uses none.
Returns a Motion on the target skeleton; its .report is the mapping and quality report.)doc");

  m.def("diff", &Diff, py::arg("a"), py::arg("b"), py::kw_only(), py::arg("joint_map") = py::none(),
        py::arg("tolerance") = py::none(), py::arg("rotation_tolerance") = frontend::kDiffRotationToleranceDeg,
        py::arg("vv_tolerance") = py::none(), py::arg("shell") = py::none(), py::arg("units") = py::none(),
        R"doc(Compare two motions numerically, as mocap diff --json.

a, b: Motions or paths. joint_map: {name in A: name in B} or the path of a JSON map.
tolerance: max joint position error in the reported unit (default 1e-6 x A's rest extent);
rotation_tolerance: degrees (default 1e-4); vv_tolerance: virtual-vertex error (default: not
checked); shell: virtual-vertex shell distance; units: the unit of reported lengths.
Returns a DiffResult: a dict with the fields of mocap diff --json, also readable as attributes
(result.max["position"], result.joints, ...); result["pass"] and result.passed say whether it
passed. result.notes lists what was assumed about units.)doc");
}

}  // namespace mocap::python
