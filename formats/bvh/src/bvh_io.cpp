// SPDX-License-Identifier: MIT
// BVH file entry points behind LoadMotion / SaveMotion.
#include <charconv>

#include "mocap/formats/bvh.h"

namespace mocap::formats {

ParseResult<LoadedMotion> LoadBvhFile(const std::string& path, const LoadOptions& options) {
  ParseResult<LoadedMotion> result;
  std::optional<std::string> bytes = ReadFileBytes(path, options.limits.max_bytes, result.diagnostics);
  if (!bytes) return result;
  BvhParseOptions parse_options;
  parse_options.strict = options.strict;
  parse_options.limits = options.limits;
  ParseResult<BvhDocument> parsed = ParseBvh(*bytes, path, parse_options);
  result.diagnostics.Append(parsed.diagnostics);
  if (!parsed.value) return result;
  const BvhDocument& doc = *parsed.value;
  ParseResult<Motion> canonical = ToCanonical(doc, path);
  result.diagnostics.Append(canonical.diagnostics);
  if (options.strict) result.diagnostics.PromoteWarnings();
  if (!canonical.value || result.diagnostics.HasErrors()) return result;

  LoadedMotion loaded;
  loaded.motion = std::move(*canonical.value);
  loaded.source.format = FileFormat::kBvh;
  loaded.source.channels.reserve(doc.joints.size());
  for (const BvhDocument::Joint& joint : doc.joints) {
    std::vector<std::string> names;
    names.reserve(joint.channels.size());
    for (BvhChannel c : joint.channels) names.emplace_back(BvhChannelName(c));
    loaded.source.channels.push_back(std::move(names));
  }
  loaded.source.frame_time_text = doc.frame_time_text;
  loaded.source.declared_frames = doc.declared_frames;
  result.value = std::move(loaded);
  return result;
}

Diagnostics SaveBvhFile(const std::string& path, const Motion& motion, const SaveOptions& options) {
  Diagnostics diagnostics;
  // A layout document built from the source's BVH channel names, when they fit this skeleton.
  BvhDocument layout;
  bool have_layout = false;
  if (options.source && options.source->channels.size() == static_cast<size_t>(motion.skeleton.joint_count())) {
    have_layout = true;
    layout.joints.resize(options.source->channels.size());
    for (size_t j = 0; j < options.source->channels.size() && have_layout; ++j) {
      for (const std::string& name : options.source->channels[j]) {
        const std::optional<BvhChannel> c = BvhChannelFromName(name);
        if (!c) {
          have_layout = false;
          break;
        }
        layout.joints[j].channels.push_back(*c);
      }
    }
    // Keep the source's Frame Time text only if it still denotes this clip's frame time.
    const std::string& text = options.source->frame_time_text;
    double value = 0;
    const auto parsed = std::from_chars(text.data(), text.data() + text.size(), value);
    if (parsed.ec == std::errc() && parsed.ptr == text.data() + text.size() && value == motion.clip.frame_time_s) {
      layout.frame_time_s = value;
      layout.frame_time_text = text;
    }
  }
  BvhFromCanonicalOptions from;
  from.layout = have_layout ? &layout : nullptr;
  from.rotation_order = options.rotation_order;
  from.rotation_order_auto = options.rotation_order_auto;
  Diagnostics conversion;
  const BvhDocument doc = FromCanonical(motion, from, conversion);
  for (const Diagnostic& d : conversion.items()) {
    Diagnostic copy = d;
    if (copy.where.file.empty()) copy.where.file = path;
    diagnostics.Report(std::move(copy));
  }
  if (options.strict) diagnostics.PromoteWarnings();
  if (diagnostics.HasErrors()) return diagnostics;
  WriteFileBytes(path, WriteBvh(doc), diagnostics);
  return diagnostics;
}

}  // namespace mocap::formats
