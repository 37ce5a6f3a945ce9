// SPDX-License-Identifier: MIT
// BVH document <-> canonical Skeleton + Clip. The one place where BVH's conventions (degrees,
// listed channel order, position channels replacing the OFFSET) are interpreted.
#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <thread>

#include "mocap/base/huge_pages.h"
#include "mocap/base/number_text.h"
#include "mocap/base/progress.h"
#include "mocap/base/vector_clones.h"
#include "bvh_internal.h"
#include "mocap/formats/bvh.h"
#include "mocap/skeleton/transform.h"
#include "mocap/skin/parallel_ranges.h"
#include "mocap/skin/vector_math.h"

namespace mocap::formats {
namespace {

using internal::NoteHugeValues;
using internal::WithFile;

std::string Shortest(double v) { return ShortestText(v); }

// Listed channel order for a rotation applied in `order` (kXYZ = Rz*Ry*Rx -> Z Y X).
std::vector<BvhChannel> RotationChannels(EulerOrder order) {
  const auto axes = EulerAxes(order);
  return {static_cast<BvhChannel>(3 + axes[2]), static_cast<BvhChannel>(3 + axes[1]), static_cast<BvhChannel>(3 + axes[0])};
}

// Rotation axes of a channel list in listed order.
std::vector<int> ListedRotationAxes(const std::vector<BvhChannel>& channels) {
  std::vector<int> axes;
  for (BvhChannel c : channels) {
    if (!IsPositionChannel(c)) axes.push_back(ChannelAxis(c));
  }
  return axes;
}

// The full order whose listed sequence starts with `listed` (missing axes appended, x, y, z).
EulerOrder CompletedOrder(std::vector<int> listed) {
  for (int a = 0; a < 3; ++a) {
    if (std::find(listed.begin(), listed.end(), a) == listed.end()) listed.push_back(a);
  }
  return *EulerOrderFromAxes(listed[2], listed[1], listed[0]);
}

std::string SanitizeName(const std::string& name) {
  std::string out = name;
  for (char& c : out) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u <= 0x20 || u == 0x7f || c == '{' || c == '}') c = '_';
  }
  if (!out.empty() && (out[0] == '#' || (out[0] == '/' && out.size() > 1 && out[1] == '/'))) out[0] = '_';
  return out;
}

// How one joint's channels map onto its rotation and translation.
struct ChannelPlan {
  std::vector<std::pair<int, uint32_t>> rotations;  // (axis, value index) in listed order
  int position_index[3] = {-1, -1, -1};
  bool has_position = false;
};

ChannelPlan PlanChannels(const BvhDocument::Joint& joint) {
  ChannelPlan plan;
  for (size_t k = 0; k < joint.channels.size(); ++k) {
    const uint32_t index = joint.first_channel + static_cast<uint32_t>(k);
    const BvhChannel c = joint.channels[k];
    if (IsPositionChannel(c)) {
      plan.position_index[ChannelAxis(c)] = static_cast<int>(index);
      plan.has_position = true;
    } else {
      plan.rotations.emplace_back(ChannelAxis(c), index);
    }
  }
  return plan;
}

// Adds the document's joints and end sites to `skeleton` and plans their channels; false
// (with an error) on a joint whose parent or channel range is invalid.
bool BuildSkeleton(const BvhDocument& doc, std::string_view file_name, Skeleton& skeleton, std::vector<ChannelPlan>& plans,
                   Diagnostics& diag) {
  for (size_t j = 0; j < doc.joints.size(); ++j) {
    const BvhDocument::Joint& joint = doc.joints[j];
    if (joint.parent >= static_cast<int32_t>(j) || joint.parent < -1 ||
        joint.first_channel + joint.channels.size() > doc.channel_count) {
      diag.Error(DiagCode::kInvalidArgument, WithFile(joint.where, file_name),
                 "document joint '" + joint.name + "' has an invalid parent or channel range");
      return false;
    }
    Transform rest;
    rest.translation = Vec3(joint.offset[0], joint.offset[1], joint.offset[2]);
    skeleton.AddJoint(joint.name, joint.parent, rest);
    for (const BvhDocument::EndSite& site : joint.end_sites) {
      EndSite e;
      e.parent = static_cast<int32_t>(j);
      e.offset = Vec3(site.offset[0], site.offset[1], site.offset[2]);
      skeleton.end_sites.push_back(e);
    }
    plans.push_back(PlanChannels(joint));
  }
  return true;
}

// Per channel, the first frame of the rows whose value's magnitude exceeds kBvhHugeValue (-1:
// none) and that value, as ParseBvh notes them for a document of the first row alone.
struct HugeNotes {
  std::vector<int64_t> frame;
  std::vector<double> value;
  explicit HugeNotes(size_t channels) : frame(channels, -1), value(channels, 0.0) {}
  // Keeps, per channel, the earlier of this note and `other`'s.
  void Merge(const HugeNotes& other) {
    for (size_t k = 0; k < frame.size(); ++k) {
      if (other.frame[k] >= 0 && (frame[k] < 0 || other.frame[k] < frame[k])) {
        frame[k] = other.frame[k];
        value[k] = other.value[k];
      }
    }
  }
};

// The first row in [begin, end) of `rows` (cc values each) with a value whose magnitude exceeds
// kBvhHugeValue, else `end`: one vectorizable test per row (rows with huge values are rare).
MOCAP_VECTOR_CLONES size_t FirstHugeRow(const double* rows, size_t cc, size_t begin, size_t end) {
  for (size_t f = begin; f < end; ++f) {
    const double* const row = rows + f * cc;
    bool any = false;
    for (size_t k = 0; k < cc; ++k) any |= std::abs(row[k]) > kBvhHugeValue;
    if (any) return f;
  }
  return end;
}

// HugeNotes of every row, scanned on `threads` workers in ranges, per channel the earliest
// range's find kept (for a document not converted whole: the conversion notes the rows it
// converts itself).
HugeNotes NoteHugeRows(const BvhDocument& doc, int threads) {
  const size_t cc = doc.channel_count;
  HugeNotes noted(cc);
  std::mutex merge;
  skin::ParallelRanges(static_cast<size_t>(doc.frame_count), threads, 512, [&](size_t begin, size_t end) {
    HugeNotes local(cc);
    for (size_t f = begin; f < end;) {
      f = FirstHugeRow(doc.motion.data(), cc, f, end);
      if (f == end) break;
      internal::NoteHugeValues(std::span<const double>(doc.motion).subspan(f * cc, cc), static_cast<int64_t>(f), local.frame,
                               local.value);
      ++f;
    }
    const std::lock_guard<std::mutex> lock(merge);
    noted.Merge(local);
  });
  return noted;
}

// Warns once per joint, at its first frame with one, of a rotation beyond 1e6 degrees, where
// sin/cos of the angle lose all precision. Every frame is scanned, converted or not: `noted`
// holds what the parser noted of the rows for a document of the first row alone, else what the
// conversion or NoteHugeRows noted of them. The warnings come in frame order, joint order within
// a frame.
void ReportExtremeRotations(const BvhDocument& doc, std::string_view file_name, const std::vector<ChannelPlan>& plans,
                            const HugeNotes& noted, Diagnostics& diag) {
  const std::vector<int64_t>& first_frame = noted.frame;
  const std::vector<double>& first_value = noted.value;
  // Per joint, the earliest of its rotation channels' (the first listed on a tie).
  struct Found {
    int64_t frame = -1;
    double deg = 0.0;
  };
  const size_t joint_count = doc.joints.size();
  std::vector<Found> found(joint_count);
  std::vector<size_t> order;
  for (size_t j = 0; j < joint_count; ++j) {
    for (const auto& [axis, index] : plans[j].rotations) {
      const int64_t f = first_frame[index];
      if (f >= 0 && (found[j].frame < 0 || f < found[j].frame)) found[j] = {f, first_value[index]};
    }
    if (found[j].frame >= 0) order.push_back(j);
  }
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return found[a].frame < found[b].frame; });
  for (size_t j : order) {
    diag.Warning(DiagCode::kBvhExtremeValue, WithFile(doc.joints[j].where, file_name),
                 "joint '" + doc.joints[j].name + "' frame " + std::to_string(found[j].frame) + ": rotation of " +
                     Shortest(found[j].deg) + " degrees is beyond 1e6 and loses precision");
  }
}

// The number of frames to convert. kFirst keeps frame 0 alone, unless a value is not finite:
// that document is converted whole, so that the checks on the clip (Clip::Validate: finite
// values) find what they would have found. From finite angles every rotation is finite and,
// normalized, unit, so for a finite document frame 0 is all those checks need. (ParseBvh rejects
// non-finite values; documents built in code may hold them.)
int64_t FramesToConvert(const BvhDocument& doc, ClipFrames frames) {
  if (doc.first_row_only) return doc.stored_rows();  // parsed: finite
  if (frames == ClipFrames::kAll) return doc.frame_count;
  const bool finite = std::all_of(doc.motion.begin(), doc.motion.end(), [](double v) { return std::isfinite(v); });
  return finite ? std::min<int64_t>(doc.frame_count, 1) : doc.frame_count;
}

// The rotation channels of a row in the order ConvertRows composes them: one flat gather per frame.
std::vector<uint32_t> PlannedRotationChannels(const std::vector<ChannelPlan>& plans) {
  std::vector<uint32_t> channels;
  for (const ChannelPlan& plan : plans) {
    for (const auto& rotation : plan.rotations) channels.push_back(rotation.second);
  }
  return channels;
}

// q = q * (rotation about `axis` by the angle whose half has sine s[f] and cosine c[f]), with
// the zero terms of the Hamilton product dropped, for the `frames` rotations q = (x[f], y[f],
// z[f], w[f]) held as structure of arrays, so that the frames loop vectorizes.
[[gnu::always_inline]] inline void MultiplyByAxisRotations(size_t frames, int axis, const double* __restrict s,
                                                           const double* __restrict c, double* __restrict x,
                                                           double* __restrict y, double* __restrict z, double* __restrict w) {
  switch (axis) {
    case 0:
      for (size_t f = 0; f < frames; ++f) {
        const double qx = x[f], qy = y[f], qz = z[f], qw = w[f];
        x[f] = c[f] * qx + s[f] * qw; y[f] = c[f] * qy + s[f] * qz; z[f] = c[f] * qz - s[f] * qy; w[f] = c[f] * qw - s[f] * qx;
      }
      break;
    case 1:
      for (size_t f = 0; f < frames; ++f) {
        const double qx = x[f], qy = y[f], qz = z[f], qw = w[f];
        x[f] = c[f] * qx - s[f] * qz; y[f] = c[f] * qy + s[f] * qw; z[f] = c[f] * qz + s[f] * qx; w[f] = c[f] * qw - s[f] * qy;
      }
      break;
    default:
      for (size_t f = 0; f < frames; ++f) {
        const double qx = x[f], qy = y[f], qz = z[f], qw = w[f];
        x[f] = c[f] * qx + s[f] * qy; y[f] = c[f] * qy - s[f] * qx; z[f] = c[f] * qz + s[f] * qw; w[f] = c[f] * qw - s[f] * qz;
      }
      break;
  }
}

// The frames of one ConvertRows call but the last (FillClip's batches), compiled as a constant.
constexpr size_t kConvertFrames = 16;

// Motion rows [first, last) as unit rotations (composed in listed order) and translation keys, per
// the plans; the hemisphere is left as each rotation comes out (MakeHemisphereContinuous). The
// sines and cosines of the rows' half angles come first, for all of them at once (vectorized:
// skin::SinCos, its value for an angle the same wherever the angle is in the batch), then each
// joint's rotations are composed for all the frames at once (channel-major arrays, frames
// inner: the loops vectorize and take no branch per channel), and the rotations' norms are
// inverted together (skin::InverseSqrt: a square root and a division per rotation in turn were
// a third of the conversion's time). Each rotation's arithmetic is the same operations in the same
// order as composing one rotation at a time, so the values are those bit for bit.
// `channels` lists a row's rotation channels in the order they are composed (PlannedRotationChannels);
// `scratch` holds the angles, their sines and cosines, the rotations and their squared norms
// (reused by the caller across calls). A row with a rotation value beyond kBvhHugeValue is
// noted in `noted` (NoteHugeValues, all its channels), found by a test in the gather itself.
// ConvertRowsOf<kFrames>: kFrames is the frame count known when compiled (the loops then have no
// remainder), or 0; ConvertRows takes the one for its batch.
template <size_t kFrames>
[[gnu::always_inline]] inline void ConvertRowsOf(const BvhDocument& doc, int64_t first, int64_t last,
                                                 const std::vector<ChannelPlan>& plans, std::span<const uint32_t> channels,
                                                 std::vector<double>& scratch, HugeNotes& noted, Clip& clip) {
  const size_t joint_count = doc.joints.size();
  const size_t per_frame = channels.size();
  const size_t frames = kFrames != 0 ? kFrames : static_cast<size_t>(last - first);
  const size_t n = per_frame * frames;
  const size_t quats = joint_count * frames;
  if (scratch.size() < 3 * n + 5 * quats) scratch.resize(3 * n + 5 * quats);
  double* const half = scratch.data();  // channel i of frame f at i * frames + f
  double* const sines = half + n;
  double* const cosines = sines + n;
  double* const qx = cosines + n;  // joint j of frame f at j * frames + f
  double* const qy = qx + quats;
  double* const qz = qy + quats;
  double* const qw = qz + quats;
  double* const norms = qw + quats;  // squared, then inverted
  const double* const rows = doc.motion.data() + static_cast<size_t>(first) * doc.channel_count;
  bool huge = false;
  for (size_t i = 0; i < per_frame; ++i) {
    const double* value = rows + channels[i];
    double* const out = half + i * frames;
    for (size_t f = 0; f < frames; ++f, value += doc.channel_count) {
      huge |= std::abs(*value) > kBvhHugeValue;
      out[f] = 0.5 * (*value * kDegToRad);
    }
  }
  if (huge) {  // rare: the rows' huge values noted, frame by frame
    for (size_t f = 0; f < frames; ++f) {
      internal::NoteHugeValues(std::span<const double>(rows + f * doc.channel_count, doc.channel_count),
                               first + static_cast<int64_t>(f), noted.frame, noted.value);
    }
  }
  skin::SinCos(std::span<const double>(half, n), sines, cosines);
  size_t k = 0;
  for (size_t j = 0; j < joint_count; ++j) {
    const size_t o = j * frames;
    std::fill_n(qx + o, frames, 0.0);
    std::fill_n(qy + o, frames, 0.0);
    std::fill_n(qz + o, frames, 0.0);
    std::fill_n(qw + o, frames, 1.0);
    for (const auto& rotation : plans[j].rotations) {
      MultiplyByAxisRotations(frames, rotation.first, sines + k * frames, cosines + k * frames, qx + o, qy + o, qz + o,
                              qw + o);
      ++k;
    }
    for (size_t f = 0; f < frames; ++f) {
      norms[o + f] = qx[o + f] * qx[o + f] + qy[o + f] * qy[o + f] + qz[o + f] * qz[o + f] + qw[o + f] * qw[o + f];
    }
  }
  // One division per rotation: four were a quarter of the conversion's time (within an ulp of them).
  skin::InverseSqrt(std::span<const double>(norms, quats), norms);
  for (size_t f = 0; f < frames; ++f) {
    const int64_t frame = first + static_cast<int64_t>(f);
    Quat* const out = clip.rotations.data() + clip.index(frame, 0);
    for (size_t j = 0; j < joint_count; ++j) {
      const size_t i = j * frames + f;
      const double inv = norms[i];
      out[j] = QuatFromXYZW(qx[i] * inv, qy[i] * inv, qz[i] * inv, qw[i] * inv);
    }
    const double* const row = rows + f * doc.channel_count;
    for (size_t j = 0; j < joint_count; ++j) {
      const ChannelPlan& plan = plans[j];
      if (!plan.has_position) continue;
      Vec3 t = Vec3::Zero();
      for (int a = 0; a < 3; ++a) {
        if (plan.position_index[a] >= 0) t[a] = row[plan.position_index[a]];
      }
      clip.translation_key(frame, static_cast<int32_t>(j)) = t;
    }
  }
}

MOCAP_VECTOR_CLONES void ConvertRows(const BvhDocument& doc, int64_t first, int64_t last, const std::vector<ChannelPlan>& plans,
                                     std::span<const uint32_t> channels, std::vector<double>& scratch, HugeNotes& noted,
                                     Clip& clip) {
  if (last - first == static_cast<int64_t>(kConvertFrames)) {
    ConvertRowsOf<kConvertFrames>(doc, first, last, plans, channels, scratch, noted, clip);
  } else {
    ConvertRowsOf<0>(doc, first, last, plans, channels, scratch, noted, clip);
  }
}

// Clip::MakeHemisphereContinuous in two passes, so that the frames' pass runs on every core and
// the serial one touches a frame per batch and joint (flips are rare: most batches need none).
// The result is the one pass's bit for bit: negating a rotation is exact and negates its dot
// with any other, so the sign each frame takes is its sign within its batch (first frame as
// it comes), times one sign per batch and joint, up to the batch's first break: a frame whose
// dot with the frame before is 0 or NaN keeps its sign whatever came before (not < 0), and the
// frames after it follow from it.
//
// Within [first, last): each rotation after the first in the hemisphere of the one before it
// (the first left as it comes); breaks[j], joint j's first break as an offset from `first`
// (last - first if none; 0 is never one).
void LocalHemisphere(int64_t first, int64_t last, Clip& clip, uint8_t* breaks) {
  for (int32_t j = 0; j < clip.joint_count; ++j) breaks[j] = static_cast<uint8_t>(last - first);
  for (int64_t f = first + 1; f < last; ++f) {
    for (int32_t j = 0; j < clip.joint_count; ++j) {
      Quat& q = clip.rotations[clip.index(f, j)];
      const double dot = q.coeffs().dot(clip.rotations[clip.index(f - 1, j)].coeffs());
      if (dot < 0) {
        q.coeffs() = -q.coeffs();
      } else if (!(dot > 0) && breaks[j] == last - first) {
        breaks[j] = static_cast<uint8_t>(f - first);
      }
    }
  }
}

// The serial pass, over batches of `batch` frames in order: batch k's first frame against the
// last of batch k - 1 (final by then); where it is to be negated, so is the batch up to its break.
void JoinHemispheres(size_t batch, const std::vector<uint8_t>& breaks, Clip& clip) {
  const size_t joints = static_cast<size_t>(clip.joint_count);
  for (int64_t b = static_cast<int64_t>(batch), k = 1; b < clip.frame_count; b += static_cast<int64_t>(batch), ++k) {
    for (int32_t j = 0; j < clip.joint_count; ++j) {
      const Quat& previous = clip.rotations[clip.index(b - 1, j)];
      if (!(clip.rotations[clip.index(b, j)].coeffs().dot(previous.coeffs()) < 0)) continue;
      const int64_t until = b + breaks[static_cast<size_t>(k) * joints + static_cast<size_t>(j)];
      for (int64_t f = b; f < until; ++f) {
        Quat& q = clip.rotations[clip.index(f, j)];
        q.coeffs() = -q.coeffs();
      }
    }
  }
}

// Gives the memory of converted motion rows back to the kernel in windows of 2 MiB (the huge
// pages ParseBvh asks for), each once all its rows are converted, by whichever range converts
// the last of them. Smaller releases split the huge pages: in 4 KiB pages per range, convert
// took 15% longer on the 2-core VM.
class RowRelease {
 public:
  RowRelease(const double* rows, size_t bytes) : base_(reinterpret_cast<uintptr_t>(rows)), end_(base_ + bytes) {
    first_window_ = base_ / kWindow;
    const size_t windows = bytes == 0 ? 0 : (end_ - 1) / kWindow - first_window_ + 1;
    left_ = std::vector<std::atomic<size_t>>(windows);
    for (size_t w = 0; w < windows; ++w) left_[w] = Overlap(w, base_, end_);
  }

  // Rows in [rows + begin, rows + end) (bytes from the start) are converted; safe to call from
  // several threads for disjoint spans.
  void Converted(size_t begin, size_t end) {
    const uintptr_t b = base_ + begin, e = base_ + end;
    if (e <= b) return;
    for (size_t w = b / kWindow - first_window_; w <= (e - 1) / kWindow - first_window_; ++w) {
      const size_t part = Overlap(w, b, e);
      if (left_[w].fetch_sub(part) == part) {
        const uintptr_t from = std::max(base_, (first_window_ + w) * kWindow);
        const uintptr_t to = std::min(end_, (first_window_ + w + 1) * kWindow);
        ReleasePages(reinterpret_cast<const void*>(from), to - from);
      }
    }
  }

 private:
  static constexpr uintptr_t kWindow = kHugePageBytes;
  // Bytes of [b, e) in window w.
  size_t Overlap(size_t w, uintptr_t b, uintptr_t e) const {
    const uintptr_t from = std::max(b, (first_window_ + w) * kWindow);
    const uintptr_t to = std::min(e, (first_window_ + w + 1) * kWindow);
    return to > from ? to - from : 0;
  }
  uintptr_t base_, end_;
  size_t first_window_ = 0;
  std::vector<std::atomic<size_t>> left_;  // per window, bytes not converted yet
};

// Frames per range of the canonical conversion on several threads: about 0.03 ms of work for 31
// joints (the 2-core VM), so that a 2,752-frame file splits in 43 ranges that balance under load
// (256 frames per range measured 3% slower there), while a range still costs little to hand out.
// A range is converted in batches of kFramesPerReport frames (kFramesPerRange is a multiple of
// it; a batch is at most 255 frames, for the hemisphere's break offsets).
constexpr size_t kFramesPerRange = 64;
constexpr size_t kFramesPerReport = kConvertFrames;
static_assert(kFramesPerRange % kFramesPerReport == 0 && kFramesPerReport < 256);

// The first `frame_count` motion rows as rotations and translations, on `threads` workers (0:
// every core). Each frame is converted by itself, so the values do not depend on the split; the
// hemisphere continuity, which chains the frames, is made per batch on the workers and joined
// after (LocalHemisphere, JoinHemispheres), the same as one pass. With `release_rows` the
// rows' memory goes back to the kernel as they are converted (RowRelease): the rows and the clip
// are not both resident whole. The huge values of the rotation channels of the rows converted
// (ConvertRows) are merged into `noted`, the earlier kept per channel.
void FillClip(const BvhDocument& doc, int64_t frame_count, const Skeleton& skeleton, const std::vector<ChannelPlan>& plans,
              int threads, bool release_rows, Clip& clip, HugeNotes& noted) {
  const size_t joint_count = doc.joints.size();
  // Translation tracks for the joints with position channels only; the others keep their offset.
  std::vector<uint8_t> animated(joint_count, 0);
  for (size_t j = 0; j < joint_count; ++j) animated[j] = plans[j].has_position ? 1 : 0;
  clip = Clip::Sized(skeleton, frame_count, doc.frame_time_s, animated);
  clip.rate = DetectFrameRate(doc.frame_time_s, doc.frame_time_text);

  // Progress is reported by the calling thread (a stage belongs to it), of the frames done by all.
  ProgressStage progress("converting", frame_count);
  const size_t row_bytes = doc.channel_count * sizeof(double);
  std::optional<RowRelease> release;
  if (release_rows) release.emplace(doc.motion.data(), static_cast<size_t>(frame_count) * row_bytes);
  const std::thread::id caller = std::this_thread::get_id();
  const std::vector<uint32_t> channels = PlannedRotationChannels(plans);
  std::atomic<int64_t> done{0};
  // Batches of kFramesPerReport frames on a fixed grid (batch k: frames from k kFramesPerReport),
  // so that the hemisphere's fix-up below knows where each starts; per batch and joint, the
  // offset of its first hemisphere break (LocalHemisphere).
  const size_t batch_count = (static_cast<size_t>(frame_count) + kFramesPerReport - 1) / kFramesPerReport;
  std::vector<uint8_t> breaks(batch_count * joint_count);
  std::mutex merge;  // of the ranges' huge-value notes
  skin::ParallelRanges(batch_count, threads, kFramesPerRange / kFramesPerReport, [&](size_t begin, size_t end) {
    std::vector<double> scratch;
    HugeNotes local(doc.channel_count);
    for (size_t k = begin; k < end; ++k) {
      const size_t b = k * kFramesPerReport;
      const size_t e = std::min(static_cast<size_t>(frame_count), b + kFramesPerReport);
      ConvertRows(doc, static_cast<int64_t>(b), static_cast<int64_t>(e), plans, channels, scratch, local, clip);
      LocalHemisphere(static_cast<int64_t>(b), static_cast<int64_t>(e), clip, breaks.data() + k * joint_count);
      if (release) release->Converted(b * row_bytes, e * row_bytes);
      // The caller's bar moves in steps of a batch.
      const int64_t now = done.fetch_add(static_cast<int64_t>(e - b)) + static_cast<int64_t>(e - b);
      if (std::this_thread::get_id() == caller) progress.Update(now);
    }
    const std::lock_guard<std::mutex> lock(merge);
    noted.Merge(local);
  });
  JoinHemispheres(kFramesPerReport, breaks, clip);
}

// DFS pre-order of the joints: the order a nested hierarchy is written (and re-read) in.
std::vector<int32_t> PreorderJoints(const Skeleton& skeleton) {
  const int32_t joint_count = skeleton.joint_count();
  std::vector<std::vector<int32_t>> children(static_cast<size_t>(joint_count));
  std::vector<int32_t> roots;
  for (int32_t j = 0; j < joint_count; ++j) {
    const int32_t p = skeleton.parents[static_cast<size_t>(j)];
    (p >= 0 ? children[static_cast<size_t>(p)] : roots).push_back(j);
  }
  std::vector<int32_t> preorder;
  preorder.reserve(static_cast<size_t>(joint_count));
  std::vector<int32_t> stack(roots.rbegin(), roots.rend());
  while (!stack.empty()) {
    const int32_t j = stack.back();
    stack.pop_back();
    preorder.push_back(j);
    const auto& c = children[static_cast<size_t>(j)];
    for (auto it = c.rbegin(); it != c.rend(); ++it) stack.push_back(*it);
  }
  return preorder;
}

// A valid BVH name for joint j not in `used` (then added to it).
std::string UniqueBvhName(const std::string& name_in, int32_t j, std::set<std::string>& used) {
  std::string name = SanitizeName(name_in);
  if (name.empty()) name = "joint_" + std::to_string(j);
  if (used.count(name)) {
    int suffix = 1;
    while (used.count(name + "_" + std::to_string(suffix))) ++suffix;
    name += "_" + std::to_string(suffix);
  }
  used.insert(name);
  return name;
}

Mat3 RotationMatrix(const Clip& clip, int64_t f, int32_t j) {
  return clip.rotations[clip.index(f, j)].normalized().toRotationMatrix();
}

// One joint's channels and their values (frames x channels), with the reconstruction errors.
struct JointValues {
  std::vector<BvhChannel> channels;
  std::vector<double> values;
  double rotation_error_rad = 0.0;
  double translation_error = 0.0;
};

// Joint j's tracks expressed in `channels` (rotations decomposed in the listed order, or
// `order` when none is listed; a joint without position channels keeps `offset`).
JointValues SolveChannels(const Clip& clip, int32_t j, const std::vector<BvhChannel>& channels, EulerOrder order,
                          const Vec3& offset) {
  JointValues out;
  out.channels = channels;
  const int64_t frames = clip.frame_count;
  const std::vector<int> listed = ListedRotationAxes(channels);
  const EulerOrder decomposition = listed.empty() ? order : CompletedOrder(listed);
  bool has_axis[3] = {false, false, false};
  bool has_pos_axis[3] = {false, false, false};
  bool has_pos = false;
  for (BvhChannel c : channels) {
    (IsPositionChannel(c) ? has_pos_axis : has_axis)[ChannelAxis(c)] = true;
    has_pos |= IsPositionChannel(c);
  }
  out.values.resize(static_cast<size_t>(frames) * channels.size());
  Vec3 previous = Vec3::Zero();
  for (int64_t f = 0; f < frames; ++f) {
    const Mat3 m = RotationMatrix(clip, f, j);
    Vec3 angles = EulerFromMatrixNear(m, decomposition, previous);
    previous = angles;
    Vec3 written_rad = Vec3::Zero();
    Vec3 deg = Vec3::Zero();
    for (int a = 0; a < 3; ++a) {
      if (has_axis[a]) {
        deg[a] = angles[a] * kRadToDeg;
        written_rad[a] = deg[a] * kDegToRad;
      }
    }
    const Quat reconstructed(MatrixFromEuler(written_rad, decomposition));
    out.rotation_error_rad = std::max(out.rotation_error_rad, RotationAngle(reconstructed, clip.rotations[clip.index(f, j)]));
    const Vec3 t = clip.translation(f, j);
    Vec3 written_t = has_pos ? Vec3::Zero() : offset;
    for (int a = 0; a < 3; ++a) {
      if (has_pos_axis[a]) written_t[a] = t[a];
    }
    out.translation_error = std::max(out.translation_error, (written_t - t).cwiseAbs().maxCoeff());
    double* row = out.values.data() + static_cast<size_t>(f) * channels.size();
    for (size_t c = 0; c < channels.size(); ++c) {
      const int axis = ChannelAxis(channels[c]);
      row[c] = IsPositionChannel(channels[c]) ? t[axis] : deg[axis];
    }
  }
  return out;
}

// Joint j's channels and values: the layout's own list when it reproduces the clip exactly
// (and the orders are not re-expressed), else the full list in the rotation order chosen as
// forced, auto, from the layout, or the common ZXY listing (kYXZ).
JointValues JointChannels(const Motion& motion, int32_t j, const BvhDocument::Joint* layout_joint,
                          const BvhFromCanonicalOptions& options) {
  const Skeleton& skeleton = motion.skeleton;
  const Clip& clip = motion.clip;
  const size_t ju = static_cast<size_t>(j);
  const bool translation_animated = ju < clip.translation_animated.size() && clip.translation_animated[ju] != 0;
  bool layout_has_position = false;
  if (layout_joint) {
    for (BvhChannel c : layout_joint->channels) layout_has_position |= IsPositionChannel(c);
  }
  const bool needs_position = skeleton.parents[ju] < 0 || translation_animated || layout_has_position;

  EulerOrder order = EulerOrder::kYXZ;
  if (layout_joint && !ListedRotationAxes(layout_joint->channels).empty()) {
    order = CompletedOrder(ListedRotationAxes(layout_joint->channels));
  }
  if (options.rotation_order) {
    order = *options.rotation_order;
  } else if (options.rotation_order_auto) {
    order = GimbalSafestOrder(clip.frame_count, [&](int64_t f) { return RotationMatrix(clip, f, j); }, order);
  }
  const Vec3& offset = skeleton.rest_local[ju].translation;
  if (layout_joint && !options.rotation_order && !options.rotation_order_auto) {
    JointValues own = SolveChannels(clip, j, layout_joint->channels, order, offset);
    if (!(own.rotation_error_rad > 1e-9 || own.translation_error != 0.0)) return own;
  }
  std::vector<BvhChannel> full;
  if (needs_position) full = {BvhChannel::kXposition, BvhChannel::kYposition, BvhChannel::kZposition};
  for (BvhChannel c : RotationChannels(order)) full.push_back(c);
  return SolveChannels(clip, j, full, order, offset);
}

// The document's Frame Time: the clip's, or (when BVH cannot hold it) its rate's or 1/30 s.
void SetFrameTime(const Clip& clip, const BvhDocument* layout, BvhDocument& doc, Diagnostics& diagnostics) {
  double frame_time = clip.frame_time_s;
  if (!(frame_time >= 1e-6) || !std::isfinite(frame_time)) {
    const double fallback = clip.rate.fps() > 0 ? clip.rate.frame_time_s() : 1.0 / 30.0;
    diagnostics.Warning(DiagCode::kLossy, SourceLocation(),
                        "frame time " + Shortest(frame_time) + " s cannot be written to BVH; wrote " + Shortest(fallback));
    frame_time = fallback;
  }
  doc.frame_time_s = frame_time;
  doc.frame_time_text = (layout && layout->frame_time_s == frame_time && !layout->frame_time_text.empty())
                            ? layout->frame_time_text
                            : Shortest(frame_time);
}

}  // namespace

namespace {

ParseResult<Motion> Canonical(const BvhDocument& doc, std::string_view file_name, ClipFrames frames, int threads,
                              bool release_rows) {
  ParseResult<Motion> result;
  Diagnostics& diag = result.diagnostics;
  const SourceLocation file_only = SourceLocation::File(file_name);
  if (doc.frame_count < 0 || doc.motion.size() != static_cast<size_t>(doc.stored_rows()) * doc.channel_count ||
      (doc.first_row_only &&
       (doc.first_huge_frame.size() != doc.channel_count || doc.first_huge_value.size() != doc.channel_count))) {
    diag.Error(DiagCode::kInvalidArgument, file_only, "document motion size does not match frame_count x channel_count");
    return result;
  }
  Motion motion;
  std::vector<ChannelPlan> plans;
  if (!BuildSkeleton(doc, file_name, motion.skeleton, plans, diag)) return result;
  if (std::string problem = motion.skeleton.Validate(); !problem.empty()) {
    diag.Error(DiagCode::kBvhDuplicateName, file_only, "invalid skeleton: " + problem);
    return result;
  }
  // The rows' huge values: noted by the parser for a document of the first row alone, or by a
  // scan of every row (before the conversion gives any back) for one not converted whole; the
  // conversion merges in its own notes of the rows it converts, the earlier kept per channel
  // (where the others noted every row, they hold those already), so that a document converted
  // whole has its rows read once. The warnings come last either way.
  const int64_t converted = FramesToConvert(doc, frames);
  HugeNotes noted(doc.channel_count);
  if (doc.first_row_only) {
    noted.frame = doc.first_huge_frame;
    noted.value = doc.first_huge_value;
  } else if (converted < doc.frame_count) {
    noted = NoteHugeRows(doc, threads);
  }
  FillClip(doc, converted, motion.skeleton, plans, threads, release_rows, motion.clip, noted);
  ReportExtremeRotations(doc, file_name, plans, noted, diag);
  result.value = std::move(motion);
  return result;
}

}  // namespace

ParseResult<Motion> ToCanonical(const BvhDocument& document, std::string_view file_name, ClipFrames frames, int threads) {
  return Canonical(document, file_name, frames, threads, /*release_rows=*/false);
}

ParseResult<Motion> ToCanonical(BvhDocument&& document, std::string_view file_name, ClipFrames frames, int threads) {
  ParseResult<Motion> result = Canonical(document, file_name, frames, threads, /*release_rows=*/true);
  std::vector<double>().swap(document.motion);
  return result;
}

BvhDocument FromCanonical(const Motion& motion, const BvhFromCanonicalOptions& options, Diagnostics& diagnostics) {
  const Skeleton& skeleton = motion.skeleton;
  const Clip& clip = motion.clip;
  const int32_t joint_count = skeleton.joint_count();
  const int64_t frames = clip.frame_count;
  SourceLocation nowhere;

  const BvhDocument* layout = options.layout;
  if (layout && layout->joints.size() != static_cast<size_t>(joint_count)) {
    diagnostics.Note(DiagCode::kLossy, nowhere, "channel layout ignored: it has a different joint count");
    layout = nullptr;
  }
  const std::vector<int32_t> preorder = PreorderJoints(skeleton);
  std::vector<int32_t> new_index(static_cast<size_t>(joint_count), -1);
  for (size_t k = 0; k < preorder.size(); ++k) new_index[static_cast<size_t>(preorder[k])] = static_cast<int32_t>(k);

  BvhDocument doc;
  doc.joints.resize(preorder.size());
  std::set<std::string> used_names;
  bool renamed = false;
  double max_rotation_error_rad = 0.0;
  double max_translation_error = 0.0;
  std::vector<JointValues> per_joint(preorder.size());
  ProgressStage progress("converting", static_cast<int64_t>(preorder.size()));
  for (size_t k = 0; k < preorder.size(); ++k) {
    const int32_t j = preorder[k];
    const size_t ju = static_cast<size_t>(j);
    BvhDocument::Joint& out = doc.joints[k];
    out.name = UniqueBvhName(skeleton.names[ju], j, used_names);
    if (out.name != skeleton.names[ju]) renamed = true;
    const int32_t parent = skeleton.parents[ju];
    out.parent = parent >= 0 ? new_index[static_cast<size_t>(parent)] : -1;
    out.is_root_keyword = parent < 0;
    const Vec3& offset = skeleton.rest_local[ju].translation;
    out.offset = {offset.x(), offset.y(), offset.z()};
    for (const EndSite& site : skeleton.end_sites) {
      if (site.parent == j) {
        BvhDocument::EndSite e;
        e.offset = {site.offset.x(), site.offset.y(), site.offset.z()};
        out.end_sites.push_back(e);
      }
    }
    progress.Update(static_cast<int64_t>(k));
    per_joint[k] = JointChannels(motion, j, layout ? &layout->joints[ju] : nullptr, options);
    max_rotation_error_rad = std::max(max_rotation_error_rad, per_joint[k].rotation_error_rad);
    max_translation_error = std::max(max_translation_error, per_joint[k].translation_error);
    out.channels = per_joint[k].channels;
    out.first_channel = doc.channel_count;
    doc.channel_count += static_cast<uint32_t>(out.channels.size());
  }

  doc.frame_count = frames;
  doc.declared_frames = frames;
  doc.motion.resize(static_cast<size_t>(frames) * doc.channel_count);
  for (size_t k = 0; k < per_joint.size(); ++k) {
    const size_t width = per_joint[k].channels.size();
    for (int64_t f = 0; f < frames; ++f) {
      std::copy_n(per_joint[k].values.data() + static_cast<size_t>(f) * width, width,
                  doc.motion.data() + static_cast<size_t>(f) * doc.channel_count + doc.joints[k].first_channel);
    }
  }
  SetFrameTime(clip, layout, doc, diagnostics);

  if (clip.has_scales()) {
    bool non_unit = false;
    for (const Vec3& s : clip.scales) non_unit |= (s - Vec3::Ones()).cwiseAbs().maxCoeff() > 1e-12;
    if (non_unit) diagnostics.Warning(DiagCode::kLossy, nowhere, "scale tracks dropped: BVH has no scale channels");
  }
  if (renamed) diagnostics.Warning(DiagCode::kLossy, nowhere, "joint names changed to be valid, unique BVH names");
  diagnostics.Note(DiagCode::kLossy, nowhere,
                   "BVH reconstruction error: rotation " + Shortest(max_rotation_error_rad * kRadToDeg) +
                       " degrees, translation " + Shortest(max_translation_error) + " units (max over the clip)");
  return doc;
}

}  // namespace mocap::formats
