// SPDX-License-Identifier: MIT
// BVH file entry points behind LoadMotion / SaveMotion, and the value-exact BVH -> BVH conversion.
#include <algorithm>
#include <charconv>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "bvh_internal.h"
#include "mocap/base/sha256.h"
#include "mocap/formats/bvh.h"

namespace mocap::formats {
namespace {

// Gives back (FileBuffer::Release) the text the parse has read once the hash has read it too;
// text the parse asks for again (Needed) is restored, and no longer waits to be given back.
class ReleaseBehind {
 public:
  ReleaseBehind(const FileBuffer& bytes, size_t hashed) : bytes_(bytes), hashed_(hashed) {}
  // The parse is through with [begin, end).
  void Read(size_t begin, size_t end) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (end <= hashed_) {
      bytes_.Release(begin, end - begin);
    } else {
      waiting_.emplace_back(begin, end);
    }
  }
  // The parse reads [begin, end) again (BvhParseOptions::text_needed): what waits for the hash
  // there stays, and what was given back is read from the file.
  bool Needed(size_t begin, size_t end) {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (size_t i = 0; i < waiting_.size();) {
      if (waiting_[i].first < end && waiting_[i].second > begin) {
        waiting_[i] = waiting_.back();
        waiting_.pop_back();
      } else {
        ++i;
      }
    }
    return bytes_.Restore(begin, end - begin);
  }
  // The hash is through with the bytes before `end`.
  void Hashed(size_t end) {
    const std::lock_guard<std::mutex> lock(mutex_);
    hashed_ = end;
    for (size_t i = 0; i < waiting_.size();) {
      if (waiting_[i].second <= hashed_) {
        bytes_.Release(waiting_[i].first, waiting_[i].second - waiting_[i].first);
        waiting_[i] = waiting_.back();
        waiting_.pop_back();
      } else {
        ++i;
      }
    }
  }

 private:
  const FileBuffer& bytes_;
  std::mutex mutex_;
  size_t hashed_;
  std::vector<std::pair<size_t, size_t>> waiting_;
};

// Reads and parses a .bvh file under the options' byte limit and strictness; with
// options.hash_source and `sha256`, also the SHA-256 of the bytes read.
ParseResult<BvhDocument> ReadBvhDocument(const std::string& path, const LoadOptions& options,
                                         std::string* sha256 = nullptr) {
  ParseResult<BvhDocument> result;
  // Where every row is kept, a large file's text is given back as the parse reads it: the text and
  // the rows are then not both in memory (53 and 54 MiB for a 56 MB file).
  const bool releasable = options.clip_frames == ClipFrames::kAll;
  const std::optional<FileBuffer> bytes = releasable ? ReadReleasableFileBuffer(path, options.limits.max_bytes, result.diagnostics)
                                                     : ReadFileBuffer(path, options.limits.max_bytes, result.diagnostics);
  if (!bytes) return result;
  // The hash reads the bytes on another thread while they are parsed (both only read them): text
  // the parse is through with is given back once the hash is past it too.
  const bool hash = sha256 && options.hash_source;
  ReleaseBehind release(*bytes, hash ? 0 : bytes->size);
  std::jthread hashing;
  if (hash) {
    hashing = std::jthread([&] {
      Sha256 hasher;
      constexpr size_t kWindow = size_t{4} << 20;
      for (size_t first = 0; first < bytes->size; first += kWindow) {
        hasher.Update(bytes->view().substr(first, kWindow));
        release.Hashed(std::min(bytes->size, first + kWindow));
      }
      *sha256 = hasher.FinishHex();
    });
  }
  BvhParseOptions parse_options;
  parse_options.strict = options.strict;
  parse_options.limits = options.limits;
  parse_options.rows = options.clip_frames;
  if (bytes->source) {
    parse_options.text_read = [&](size_t begin, size_t end) { release.Read(begin, end); };
    parse_options.text_needed = [&](size_t begin, size_t end) { return release.Needed(begin, end); };
  }
  ParseResult<BvhDocument> parsed = ParseBvh(bytes->view(), path, parse_options);
  if (hashing.joinable()) hashing.join();
  result.diagnostics.Append(parsed.diagnostics);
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
