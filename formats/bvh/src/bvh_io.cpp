// SPDX-License-Identifier: MIT
// BVH file entry points behind LoadMotion / SaveMotion, and the value-exact BVH -> BVH conversion.
#include <algorithm>
#include <atomic>
#include <charconv>
#include <thread>
#include <utility>
#include <vector>

#include "bvh_internal.h"
#include "mocap/base/sha256.h"
#include "mocap/formats/bvh.h"

namespace mocap::formats {
namespace {

// The hash's window (at namespace scope: a local constant would be captured by reference by the
// hash thread, and go out of scope before it).
constexpr size_t kHashWindow = size_t{1} << 20;
// What of a large file is read at once, for its header (one huge page: CMU's are 10 KB or so).
constexpr size_t kLazyHeadBytes = size_t{2} << 20;

// Reads and parses a .bvh file under the options' byte limit and strictness; with
// options.hash_source and `sha256`, also the SHA-256 of the bytes read.
ParseResult<BvhDocument> ReadBvhDocument(const std::string& path, const LoadOptions& options,
                                         std::string* sha256 = nullptr) {
  ParseResult<BvhDocument> result;
  // A large file is read in as the parse reads it, a window at a time into the memory the window
  // before was given back from (ReadLazyFileBuffer, BvhParseOptions::text_loaded_end): not all
  // into fresh memory first, and the text and the rows are not both in memory (53 and 54 MiB for
  // a 56 MB file).
  const std::optional<FileBuffer> bytes = ReadLazyFileBuffer(path, options.limits.max_bytes, kLazyHeadBytes, result.diagnostics);
  if (!bytes) return result;
  // The hash reads the bytes on another thread while they are parsed, a window at a time copied
  // out of the buffer (FileBuffer::CopyOut), or from the file where the parse gave them back
  // first: the parse gives back its text at once, not after the hash (which, on a busy machine,
  // had not started before the parse was done, and every byte was held to the end).
  const bool hash = sha256 && options.hash_source;
  std::atomic<bool> hash_failed{false};
  std::jthread hashing;
  if (hash) {
    std::vector<char> window(std::min(kHashWindow, bytes->size));  // here: out of memory throws on this thread
    hashing = std::jthread([&, window = std::move(window)](std::stop_token stop) mutable {
      Sha256 hasher;
      for (size_t first = 0; first < bytes->size; first += kHashWindow) {
        const size_t n = std::min(kHashWindow, bytes->size - first);
        if (stop.stop_requested()) return;  // the parse failed: no hash is wanted
        if (!bytes->CopyOut(first, n, window.data())) {
          hash_failed = true;
          return;
        }
        hasher.Update(std::string_view(window.data(), n));
      }
      *sha256 = hasher.FinishHex();
    });
  }
  BvhParseOptions parse_options;
  parse_options.strict = options.strict;
  parse_options.limits = options.limits;
  parse_options.rows = options.clip_frames;
  if (bytes->loaded == bytes->size) parse_options.text_first_nul = bytes->first_nul;
  parse_options.text_loaded_end = bytes->loaded;
  if (bytes->source) {
    parse_options.text_read = [&](size_t begin, size_t end) { bytes->Release(begin, end - begin); };
    parse_options.text_needed = [&](size_t begin, size_t end) { return bytes->Restore(begin, end - begin); };
  }
  ParseResult<BvhDocument> parsed = ParseBvh(bytes->view(), path, parse_options);
  if (hashing.joinable()) {
    if (!parsed.ok()) hashing.request_stop();
    hashing.join();
  }
  result.diagnostics.Append(parsed.diagnostics);
  if (hash_failed && parsed.ok()) {
    result.diagnostics.Error(DiagCode::kIo, SourceLocation::File(path),
                             "the file could not be read again for its hash, or changed while it was read");
    return result;
  }
  result.value = std::move(parsed.value);
  return result;
}

// FromCanonical for a document to be written to `path`: its notes without a file are filed
// under that path.
BvhDocument FromCanonicalFor(const std::string& path, const Motion& motion, const BvhFromCanonicalOptions& options,
                             Diagnostics& diagnostics) {
  Diagnostics conversion;
  BvhDocument doc = FromCanonical(motion, options, conversion);
  for (const Diagnostic& d : conversion.items()) {
    Diagnostic copy = d;
    copy.where = internal::WithFile(copy.where, path);
    diagnostics.Report(std::move(copy));
  }
  return doc;
}

}  // namespace

ParseResult<LoadedMotion> LoadBvhFile(const std::string& path, const LoadOptions& options) {
  ParseResult<LoadedMotion> result;
  std::string sha256;
  ParseResult<BvhDocument> parsed = ReadBvhDocument(path, options, &sha256);
  result.diagnostics.Append(parsed.diagnostics);
  if (!parsed.value) return result;
  BvhDocument& doc = *parsed.value;
  // Its rows are consumed: only the hierarchy and timing are read below.
  ParseResult<Motion> canonical = ToCanonical(std::move(doc), path, options.clip_frames);
  result.diagnostics.Append(canonical.diagnostics);
  if (options.strict) result.diagnostics.PromoteWarnings();
  if (!canonical.value || result.diagnostics.HasErrors()) return result;

  LoadedMotion loaded;
  loaded.motion = std::move(*canonical.value);
  loaded.source.format = FileFormat::kBvh;
  loaded.source.sha256 = std::move(sha256);
  loaded.source.channels.reserve(doc.joints.size());
  for (const BvhDocument::Joint& joint : doc.joints) {
    std::vector<std::string> names;
    names.reserve(joint.channels.size());
    for (BvhChannel c : joint.channels) names.emplace_back(BvhChannelName(c));
    loaded.source.channels.push_back(std::move(names));
  }
  loaded.source.frame_time_text = doc.frame_time_text;
  loaded.source.declared_frames = doc.declared_frames;
  if (loaded.motion.clip.frame_count != doc.frame_count) loaded.source.frame_count = doc.frame_count;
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
  const BvhDocument doc = FromCanonicalFor(path, motion, from, diagnostics);
  if (options.strict) diagnostics.PromoteWarnings();
  if (diagnostics.HasErrors()) return diagnostics;
  WriteFileBytes(path, WriteBvh(doc), diagnostics);
  return diagnostics;
}

ParseResult<std::string> ConvertBvhFile(const std::string& in_path, const std::string& out_path,
                                        const BvhConvertOptions& options) {
  ParseResult<std::string> result;
  ParseResult<BvhDocument> parsed = ReadBvhDocument(in_path, options.load);
  result.diagnostics.Append(parsed.diagnostics);
  if (!parsed.ok()) return result;
  BvhDocument& document = *parsed.value;
  if (options.frames) {
    int64_t first = 0, last = 0;
    if (!options.frames(document.frame_count, first, last)) return result;
    KeepFrames(document, first, last);
  }
  // The canonical conversion validates the document even when the orders are kept.
  ParseResult<Motion> canonical = ToCanonical(document, in_path);
  result.diagnostics.Append(canonical.diagnostics);
  if (!canonical.ok()) return result;

  if (!options.rotation_order && !options.rotation_order_auto) {
    result.value = WriteBvh(document);
  } else {
    BvhFromCanonicalOptions from;
    from.layout = &document;
    from.rotation_order = options.rotation_order;
    from.rotation_order_auto = options.rotation_order_auto;
    result.value = WriteBvh(FromCanonicalFor(out_path, *canonical.value, from, result.diagnostics));
  }
  if (options.load.strict) result.diagnostics.PromoteWarningsIfLossy();
  if (!result.diagnostics.HasErrors()) WriteFileBytes(out_path, *result.value, result.diagnostics);
  if (result.diagnostics.HasErrors()) result.value.reset();
  return result;
}

}  // namespace mocap::formats
