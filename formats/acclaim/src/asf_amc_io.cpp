// SPDX-License-Identifier: MIT
// LoadMotion/SaveMotion entry points for .asf and .amc.
//
// Loading an .amc needs its skeleton: LoadOptions::skeleton_path, else auto-pairing in the
// AMC's own folder (no other folder, no symlinks, never a path taken from file contents): the
// .asf files there whose bones cover the bones of the AMC's first frame; exactly one -> used;
// several -> the one whose file stem begins the AMC's stem (CMU: 01.asf for 01_01.amc), if
// exactly one does. The choice is reported as a note (AMC310). An .asf alone loads as its rest
// pose, one frame. AMC timing: LoadOptions::fps, default 120 (CMU).
//
// Saving X.amc writes X.amc and the skeleton (SaveOptions::skeleton_out_path, default X.asf);
// saving X.asf writes only the skeleton (the motion's frames are reported as lossy). When the
// motion came from an ASF (SourceInfo::asf_text) with the same joints, that ASF is reproduced
// (axes, dofs, limits, units) and the AMC holds its dofs; otherwise FromCanonical builds one.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "asf_amc_text.h"
#include "mocap/base/atomic_output.h"
#include "mocap/base/file_io.h"
#include "mocap/base/sha256.h"
#include "mocap/formats/asf_amc.h"

namespace mocap::formats {
namespace {

using internal::FormatDouble;
using internal::ToLower;

namespace fs = std::filesystem;

std::string UnitsText(const AsfDocument& asf) {
  std::string out;
  auto add = [&](const std::string& s) { out += (out.empty() ? "" : ", ") + s; };
  if (asf.units.length) add("length " + FormatDouble(*asf.units.length));
  if (asf.units.mass) add("mass " + FormatDouble(*asf.units.mass));
  add(std::string("angle ") + (asf.units.angle_unit() == AngleUnit::kDegrees ? "deg" : "rad"));
  for (const auto& [k, v] : asf.units.other) add(k + " " + v);
  return out + " (ASF :units; length L: 1 unit = 1/L inch, the CMU convention)";
}

// The source ASF's layout (bone directions and lengths) fits the motion only while the motion
// is still in that ASF's unit and axes (ASF declares none: glTF's are assumed).
bool LayoutCoordinatesMatch(const AsfDocument& asf, const CoordinateSystem& coords) {
  if (!(coords.axes == kGltfAxes)) return false;
  const bool declared = asf.units.length && *asf.units.length > 0;
  if (!declared) return !coords.unit_known();
  const double mpu = AsfLengthToMetersPerUnit(*asf.units.length);
  return coords.unit_known() && std::abs(mpu - coords.meters_per_unit) <= 1e-12 * mpu;
}

struct Skeleton_ {
  std::string path;
  std::string text;
  AsfDocument doc;
};

bool Covers(const AsfDocument& asf, const std::vector<std::string>& names) {
  for (const std::string& n : names) {
    if (n != "root" && !asf.FindBone(n)) return false;
  }
  return true;
}

std::optional<Skeleton_> PairSkeleton(const std::string& amc_path, std::string_view amc_text, const LoadOptions& options,
                                      Diagnostics& diag) {
  const std::vector<std::string> names = AmcFirstFrameBoneNames(amc_text);
  fs::path dir = fs::path(amc_path).parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  std::vector<fs::path> files;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::directory_entry& e = *it;
    std::error_code ec2;
    if (e.is_symlink(ec2) || !e.is_regular_file(ec2)) continue;
    if (ToLower(e.path().extension().string()) != ".asf") continue;
    files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<Skeleton_> fits;
  AsfAmcParseOptions po;
  po.limits = options.limits;
  for (const fs::path& f : files) {
    Diagnostics quiet;
    auto text = ReadFileBytes(f.string(), options.limits.max_bytes, quiet);
    if (!text) continue;
    auto parsed = ParseAsf(*text, f.string(), po);
    if (!parsed.ok() || !Covers(*parsed.value, names)) continue;
    fits.push_back({f.string(), std::move(*text), std::move(*parsed.value)});
  }
  const std::string stem = fs::path(amc_path).stem().string();
  auto list = [&]() {
    std::string s;
    for (const auto& c : fits) s += (s.empty() ? "" : ", ") + fs::path(c.path).filename().string();
    return s;
  };
  if (fits.size() == 1) {
    diag.Note(DiagCode::kAmcPairing, SourceLocation::File(amc_path), "paired with skeleton '" + fits[0].path + "' (the only .asf here that fits)");
    return std::move(fits[0]);
  }
  if (fits.empty()) {
    diag.Error(DiagCode::kAmcPairing, SourceLocation::File(amc_path),
               "no .asf in '" + dir.string() + "' has the bones of this AMC; give the skeleton (--skeleton)");
    return std::nullopt;
  }
  std::vector<size_t> prefixed;
  for (size_t i = 0; i < fits.size(); ++i) {
    const std::string s = fs::path(fits[i].path).stem().string();
    if (!s.empty() && stem.compare(0, s.size(), s) == 0) prefixed.push_back(i);
  }
  if (prefixed.size() == 1) {
    Skeleton_& pick = fits[prefixed[0]];
    diag.Note(DiagCode::kAmcPairing, SourceLocation::File(amc_path),
              "paired with skeleton '" + pick.path + "' (its name begins the AMC's; skeletons that fit: " + list() + ")");
    return std::move(pick);
  }
  diag.Error(DiagCode::kAmcPairing, SourceLocation::File(amc_path),
             "several skeletons fit this AMC (" + list() + "); choose one (--skeleton)");
  return std::nullopt;
}

}  // namespace

ParseResult<LoadedMotion> LoadAsfAmcFile(const std::string& path, const LoadOptions& options) {
  ParseResult<LoadedMotion> result;
  Diagnostics& diag = result.diagnostics;
  const bool is_amc = FormatFromPath(path) == FileFormat::kAmc;
  AsfAmcParseOptions po;
  po.strict = options.strict;
  po.limits = options.limits;
  // Read into place (huge pages, no copy) and given back once parsed: the canonical clip is
  // built from the document alone. An AMC whose every frame is kept gives its text back as it
  // is parsed: the text and the values are then not both in memory whole (48 and 30 MiB for a
  // 51 MB file).
  std::optional<FileBuffer> text = is_amc && options.clip_frames == ClipFrames::kAll
                                       ? ReadReleasableFileBuffer(path, options.limits.max_bytes, diag)
                                       : ReadFileBuffer(path, options.limits.max_bytes, diag);
  if (!text) return result;
  std::string sha256 = options.hash_source ? Sha256Hex(text->view()) : std::string();

  std::optional<Skeleton_> skel;
  if (!is_amc) {
    skel = Skeleton_{path, std::string(text->view()), {}};
  } else if (!options.skeleton_path.empty()) {
    auto asf_text = ReadFileBytes(options.skeleton_path, options.limits.max_bytes, diag);
    if (!asf_text) return result;
    skel = Skeleton_{options.skeleton_path, std::move(*asf_text), {}};
  } else {
    skel = PairSkeleton(path, text->view(), options, diag);
    if (!skel) return result;
  }
  auto asf = ParseAsf(skel->text, skel->path, po);
  diag.Append(asf.diagnostics);
  if (!asf.ok()) return result;
  const FrameRate rate = options.fps.value_or(FrameRate::Rational(120, 1));
  std::optional<AmcDocument> amc;
  if (is_amc) {
    po.frames = options.clip_frames;
    po.text_read = [&](size_t begin, size_t end) { text->Release(begin, end - begin); };
    auto parsed = ParseAmc(text->view(), path, *asf.value, po);
    diag.Append(parsed.diagnostics);
    if (!parsed.ok()) return result;
    amc = std::move(parsed.value);
  }
  text.reset();
  // Read before the values are consumed.
  const bool euler_principal = amc && AmcAnglesArePrincipal(*asf.value, *amc);
  // The values are consumed: only the tracks and the frame count are read below.
  auto canonical = amc ? ToCanonical(*asf.value, std::move(*amc), rate, path, options.clip_frames)
                       : ToCanonical(*asf.value, nullptr, rate, path, options.clip_frames);
  diag.Append(canonical.diagnostics);
  if (options.strict) diag.PromoteWarnings();
  if (!canonical.ok() || diag.HasErrors()) return result;
  LoadedMotion loaded;
  loaded.motion = std::move(*canonical.value);
  loaded.motion.clip.name = asf.value->name;
  loaded.source.format = is_amc ? FileFormat::kAmc : FileFormat::kAsf;
  loaded.source.channels = BvhChannelsForCanonical(*asf.value);
  loaded.source.units = UnitsText(*asf.value);
  loaded.source.sha256 = std::move(sha256);
  auto acclaim = std::make_shared<AcclaimSource>();
  acclaim->asf_text = std::move(skel->text);
  acclaim->euler_principal = euler_principal;
  if (amc && loaded.motion.clip.frame_count != amc->frame_count()) loaded.source.frame_count = amc->frame_count();
  loaded.source.format_source = std::move(acclaim);
  result.value = std::move(loaded);
  return result;
}

Diagnostics SaveAsfAmcFile(const std::string& path, const Motion& motion, const SaveOptions& options) {
  Diagnostics diag;
  const bool is_amc = FormatFromPath(path) == FileFormat::kAmc;
  const auto* acclaim =
      options.source ? dynamic_cast<const AcclaimSource*>(options.source->format_source.get()) : nullptr;
  std::optional<AsfDocument> layout;
  if (acclaim && !acclaim->asf_text.empty()) {
    auto parsed = ParseAsf(acclaim->asf_text, "source skeleton", AsfAmcParseOptions{});
    if (parsed.ok() && LayoutCoordinatesMatch(*parsed.value, motion.skeleton.coords)) layout = std::move(parsed.value);
  }
  std::vector<std::vector<std::string>> forced;
  AsfFromCanonicalOptions fo;
  fo.layout = layout ? &*layout : nullptr;
  if (options.rotation_order || options.rotation_order_auto) {
    static constexpr const char* kRot[3] = {"Xrotation", "Yrotation", "Zrotation"};
    const int32_t joints = motion.skeleton.joint_count();
    forced.resize(static_cast<size_t>(joints));
    for (int32_t j = 0; j < joints; ++j) {
      EulerOrder order = options.rotation_order.value_or(EulerOrder::kXYZ);
      if (options.rotation_order_auto) {
        order = GimbalSafestOrder(
            motion.clip.frame_count,
            [&](int64_t f) { return motion.clip.rotations[motion.clip.index(f, j)].toRotationMatrix(); }, order);
      }
      const auto axes = EulerAxes(order);
      forced[static_cast<size_t>(j)] = {kRot[axes[2]], kRot[axes[1]], kRot[axes[0]]};
    }
    fo.channels = &forced;
    fo.layout = nullptr;
  } else if (options.source) {
    fo.channels = &options.source->channels;
    fo.principal_angles = acclaim && acclaim->euler_principal;
  }
  const std::string motion_error = motion.skeleton.Validate();
  if (!motion_error.empty() || !motion.clip.Validate(motion.skeleton).empty()) {
    diag.Error(DiagCode::kInvalidArgument, SourceLocation::File(path), "invalid motion: " + motion_error + motion.clip.Validate(motion.skeleton));
    return diag;
  }
  AsfAmcDocuments docs = FromCanonical(motion, fo, diag);
  if (!is_amc && motion.clip.frame_count > 1) {
    diag.Warning(DiagCode::kLossy, SourceLocation::File(path),
                 "an .asf holds only the skeleton; " + std::to_string(motion.clip.frame_count) + " frames not written (write an .amc)");
  }
  if (options.strict) diag.PromoteWarnings();
  if (diag.HasErrors()) return diag;
  std::string asf_path = path;
  OutputGroup outputs;  // the .amc and its .asf appear together
  if (is_amc) {
    asf_path = options.skeleton_out_path.empty() ? fs::path(path).replace_extension(".asf").string() : options.skeleton_out_path;
    if (!WriteFileBytes(path, WriteAmc(docs.amc), diag)) return diag;
  }
  if (WriteFileBytes(asf_path, WriteAsf(docs.asf), diag)) outputs.Commit(diag);
  return diag;
}

}  // namespace mocap::formats
