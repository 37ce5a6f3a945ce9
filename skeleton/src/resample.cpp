// SPDX-License-Identifier: MIT
#include "mocap/skeleton/resample.h"

#include <algorithm>
#include <cmath>
#include <iterator>

namespace mocap {
namespace {

__extension__ typedef __int128 Int128;  // exact rational time arithmetic

// Position of time t on the source frame axis, as an integer frame plus a fraction.
struct SourcePosition {
  int64_t frame = 0;
  double fraction = 0.0;  // in [0, 1); exactly 0 when t coincides with a key
};

SourcePosition Locate(const Clip& clip, double t_s) {
  SourcePosition p;
  if (clip.frame_count <= 1) return p;
  const double x = (t_s - clip.start_time_s) / clip.frame_time_s;
  if (!(x > 0)) return p;
  const double last = static_cast<double>(clip.frame_count - 1);
  if (x >= last) {
    p.frame = clip.frame_count - 1;
    return p;
  }
  double whole = std::floor(x);
  double frac = x - whole;
  // Snap times within rounding noise of a key onto the key.
  if (frac < 1e-9) frac = 0;
  if (frac > 1 - 1e-9) {
    frac = 0;
    whole += 1;
  }
  p.frame = static_cast<int64_t>(whole);
  p.fraction = frac;
  return p;
}

// Stores `key` as the key of joint j at frame k (its scale only where `clip` has scale tracks).
void SetKey(Clip& clip, int64_t k, int32_t j, const Transform& key) {
  const size_t o = clip.index(k, j);
  clip.rotations[o] = key.rotation;
  if (clip.has_translation_track(j)) clip.translation_key(k, j) = key.translation;  // else static
  if (clip.has_scales()) clip.scales[o] = key.scale;
}

Vec3 Lerp(const Vec3& a, const Vec3& b, double u) { return a + (b - a) * u; }

// Catmull-Rom Hermite between p1 and p2 with neighbours p0, p3.
Vec3 CatmullRom(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& p3, double u) {
  const Vec3 m1 = 0.5 * (p2 - p0);
  const Vec3 m2 = 0.5 * (p3 - p1);
  const double u2 = u * u, u3 = u2 * u;
  return (2 * u3 - 3 * u2 + 1) * p1 + (u3 - 2 * u2 + u) * m1 + (-2 * u3 + 3 * u2) * p2 + (u3 - u2) * m2;
}

// Squad inner control point at key i (Shoemake).
Quat SquadControl(const Quat& prev, const Quat& cur, const Quat& next) {
  const Quat inv = cur.conjugate();
  const Vec3 l = QuatLog(inv * SameHemisphere(next, cur)) + QuatLog(inv * SameHemisphere(prev, cur));
  return cur * QuatExp(-0.25 * l);
}

// `at(f)`: the track's value at frame f.
template <typename At>
Vec3 InterpVec(const At& at, const Clip& clip, const SourcePosition& p, TranslationInterp mode) {
  const Vec3 a = at(p.frame);
  if (p.fraction == 0) return a;
  const Vec3 b = at(p.frame + 1);
  switch (mode) {
    case TranslationInterp::kNearest: return p.fraction <= 0.5 ? a : b;
    case TranslationInterp::kLinear: return Lerp(a, b, p.fraction);
    case TranslationInterp::kCubic: {
      const Vec3 p0 = at(std::max<int64_t>(p.frame - 1, 0));
      const Vec3 p3 = at(std::min<int64_t>(p.frame + 2, clip.frame_count - 1));
      // One-sided tangents at the ends: mirror the missing neighbour.
      const Vec3 q0 = p.frame == 0 ? Vec3(2 * a - b) : p0;
      const Vec3 q3 = p.frame + 2 >= clip.frame_count ? Vec3(2 * b - a) : p3;
      return CatmullRom(q0, a, b, q3, p.fraction);
    }
  }
  return a;
}

Vec3 InterpTranslation(const Clip& clip, int32_t j, const SourcePosition& p, TranslationInterp mode) {
  if (!clip.has_translation_track(j)) return clip.static_translations[static_cast<size_t>(j)];
  return InterpVec([&](int64_t f) -> const Vec3& { return clip.translation_keys[clip.translation_index(f, clip.translation_track[static_cast<size_t>(j)])]; },
                   clip, p, mode);
}

Vec3 InterpScale(const Clip& clip, int32_t j, const SourcePosition& p, TranslationInterp mode) {
  return InterpVec([&](int64_t f) -> const Vec3& { return clip.scales[clip.index(f, j)]; }, clip, p, mode);
}

// `to` gets the translation tracks (and static translations) `from` has, sized for its frames.
void SizeLike(const Clip& from, Clip& to) {
  const size_t n = static_cast<size_t>(to.frame_count) * static_cast<size_t>(from.joint_count);
  to.rotations.resize(n);
  to.translation_track = from.translation_track;
  to.translation_track_count = from.translation_track_count;
  to.static_translations = from.static_translations;
  to.translation_keys.resize(static_cast<size_t>(to.frame_count) * static_cast<size_t>(from.translation_track_count));
  if (from.has_scales()) to.scales.resize(n);
}

Quat InterpRot(const Clip& clip, int32_t j, const SourcePosition& p, RotationInterp mode) {
  const Quat& a = clip.rotations[clip.index(p.frame, j)];
  if (p.fraction == 0) return a;
  const Quat& b = clip.rotations[clip.index(p.frame + 1, j)];
  switch (mode) {
    case RotationInterp::kNearest: return p.fraction <= 0.5 ? a : b;
    case RotationInterp::kSlerp: return Slerp(a, b, p.fraction);
    case RotationInterp::kCubic: {
      const Quat& q0 = clip.rotations[clip.index(std::max<int64_t>(p.frame - 1, 0), j)];
      const Quat& q3 = clip.rotations[clip.index(std::min<int64_t>(p.frame + 2, clip.frame_count - 1), j)];
      const Quat bb = SameHemisphere(b, a);
      const Quat s1 = SquadControl(q0, a, bb);
      const Quat s2 = SquadControl(a, bb, SameHemisphere(q3, bb));
      const double u = p.fraction;
      return Slerp(Slerp(a, bb, u), Slerp(s1, s2, u), 2 * u * (1 - u)).normalized();
    }
  }
  return a;
}

// Exact frame index when target frame k (at rate `to`) coincides with a source key.
bool CoincidentKey(const Clip& clip, const FrameRate& to, int64_t k, int64_t& source_frame) {
  if (!clip.rate.is_rational() || !to.is_rational()) return false;
  // t = k * to.den / to.num; source index = t * src.num / src.den.
  const Int128 num = static_cast<Int128>(k) * to.den * clip.rate.num;
  const Int128 den = static_cast<Int128>(to.num) * clip.rate.den;
  if (num % den != 0) return false;
  source_frame = static_cast<int64_t>(num / den);
  return source_frame < clip.frame_count;
}

// Gaussian kernel around continuous source position x: frames [lo, lo + weights.size()).
struct Kernel {
  int64_t lo = 0;
  int64_t centre = 0;  // nearest source frame: the tangent-space reference
  std::vector<double> weights;  // normalized to sum 1
};

void MakeKernel(const Clip& clip, double x, double sigma, Kernel& k) {
  const int64_t radius = static_cast<int64_t>(std::ceil(3 * sigma));
  k.centre = std::clamp<int64_t>(static_cast<int64_t>(std::llround(x)), 0, clip.frame_count - 1);
  k.lo = std::max<int64_t>(0, static_cast<int64_t>(std::floor(x)) - radius);
  const int64_t hi = std::min<int64_t>(clip.frame_count - 1, static_cast<int64_t>(std::ceil(x)) + radius);
  k.weights.resize(static_cast<size_t>(hi - k.lo + 1));
  double sum = 0;
  for (int64_t i = k.lo; i <= hi; ++i) {
    const double d = static_cast<double>(i) - x;
    const double w = std::exp(-0.5 * d * d / (sigma * sigma));
    k.weights[static_cast<size_t>(i - k.lo)] = w;
    sum += w;
  }
  for (double& w : k.weights) w /= sum;
}

// Low-pass of one joint's tracks with kernel `k`.
void Filtered(const Clip& clip, int32_t j, const Kernel& k, Quat& rot, Vec3& trans, Vec3* scale) {
  const Quat ref = clip.rotations[clip.index(k.centre, j)];
  const Quat ref_inv = ref.conjugate();
  Vec3 log_sum = Vec3::Zero(), t_sum = Vec3::Zero(), s_sum = Vec3::Zero();
  for (size_t n = 0; n < k.weights.size(); ++n) {
    const double w = k.weights[n];
    const size_t idx = clip.index(k.lo + static_cast<int64_t>(n), j);
    log_sum += w * QuatLog(SameHemisphere(ref_inv * clip.rotations[idx], QuatIdentity()));
    t_sum += w * clip.translation(k.lo + static_cast<int64_t>(n), j);
    if (scale) s_sum += w * clip.scales[idx];
  }
  rot = (ref * QuatExp(log_sum)).normalized();
  trans = t_sum;
  if (scale) *scale = s_sum;
}

// Joints whose tracks hold nothing the target grid cannot carry: every target frame
// coincides with a source key, and every source frame equals the interpolation (with the
// interpolants) of those keys, as after an upsampling. Filtering them could only
// blur; their coincident keys are taken exactly.
std::vector<uint8_t> BandLimitedJoints(const Clip& clip, const FrameRate& rate, int64_t frames, const ResampleOptions& options) {
  std::vector<uint8_t> flags(static_cast<size_t>(clip.joint_count), 0);
  Clip coarse;
  coarse.joint_count = clip.joint_count;
  coarse.frame_count = frames;
  coarse.start_time_s = clip.start_time_s;
  coarse.rate = rate;
  coarse.frame_time_s = static_cast<double>(rate.den) / static_cast<double>(rate.num);
  SizeLike(clip, coarse);
  for (int64_t k = 0; k < frames; ++k) {
    int64_t src = 0;
    if (!CoincidentKey(clip, rate, k, src)) return flags;  // not an integer decimation
    for (int32_t j = 0; j < clip.joint_count; ++j) SetKey(coarse, k, j, clip.Local(src, j));
  }
  // A track counts as band-limited when any of the interpolants (the requested one first)
  // reproduces it: the up-sampling may have used another one than this down-sampling.
  const double coarse_end = coarse.start_time_s + coarse.duration_s();
  const ResampleOptions variants[] = {
      options,
      {RotationInterp::kSlerp, TranslationInterp::kLinear, false},
      {RotationInterp::kCubic, TranslationInterp::kCubic, false},
      {RotationInterp::kNearest, TranslationInterp::kNearest, false},
  };
  for (size_t v = 0; v < std::size(variants); ++v) {
    const ResampleOptions& variant = variants[v];
    // The requested interpolants are checked first; the same pair is not checked twice.
    if (v > 0 && variant.rotation == options.rotation && variant.translation == options.translation) continue;
    // Only joints no earlier variant accepted are checked again.
    std::vector<uint8_t> ok(static_cast<size_t>(clip.joint_count), 0);
    int32_t remaining = 0;
    for (size_t j = 0; j < ok.size(); ++j) {
      ok[j] = flags[j] ? 0 : 1;
      remaining += ok[j];
    }
    for (int64_t f = 0; f < clip.frame_count && remaining > 0; ++f) {
      const double t = clip.start_time_s + static_cast<double>(f) * clip.frame_time_s;
      if (t > coarse_end + 1e-9 * clip.frame_time_s) break;  // tail past the last target frame is not output
      const SourcePosition p = Locate(coarse, t);
      for (int32_t j = 0; j < clip.joint_count; ++j) {
        if (!ok[static_cast<size_t>(j)]) continue;
        const size_t i = clip.index(f, j);
        const Quat rot = InterpRot(coarse, j, p, variant.rotation);
        const Vec3 trans = InterpTranslation(coarse, j, p, variant.translation);
        const Vec3 source = clip.translation(f, j);
        const double scale = 1.0 + source.norm();
        bool same = RotationAngle(rot, clip.rotations[i]) <= 1e-9 && (trans - source).norm() <= 1e-9 * scale;
        if (same && clip.has_scales()) same = (InterpScale(coarse, j, p, variant.translation) - clip.scales[i]).norm() <= 1e-9;
        if (!same) {
          ok[static_cast<size_t>(j)] = 0;
          --remaining;
        }
      }
    }
    for (size_t j = 0; j < ok.size(); ++j) flags[j] = flags[j] | ok[j];
  }
  return flags;
}

}  // namespace

Vec3 QuatLog(const Quat& q) {
  const double s = q.vec().norm();
  if (s < 1e-300) return Vec3::Zero();
  const double angle = std::atan2(s, q.w());  // half angle
  return q.vec() * (angle / s);
}

Quat QuatExp(const Vec3& v) {
  const double a = v.norm();
  if (a < 1e-300) return QuatIdentity();
  const double s = std::sin(a) / a;
  return QuatFromXYZW(v.x() * s, v.y() * s, v.z() * s, std::cos(a));
}

Quat Slerp(const Quat& a, const Quat& b_in, double u) {
  if (u == 0) return a;
  const Quat b = SameHemisphere(b_in, a);
  if (u == 1) return b_in;
  const double d = std::clamp(a.coeffs().dot(b.coeffs()), -1.0, 1.0);
  if (d > 0.9995) return Quat((a.coeffs() * (1 - u) + b.coeffs() * u).normalized());
  // Via the relative rotation: accurate for small and large angles.
  return (a * QuatExp(u * QuatLog(a.conjugate() * b))).normalized();
}

void SampleLocalPose(const Clip& clip, double t_s, const ResampleOptions& options, std::vector<Transform>& out) {
  out.resize(static_cast<size_t>(clip.joint_count));
  if (clip.frame_count == 0) return;
  const SourcePosition p = Locate(clip, t_s);
  for (int32_t j = 0; j < clip.joint_count; ++j) {
    Transform& t = out[static_cast<size_t>(j)];
    t.rotation = InterpRot(clip, j, p, options.rotation);
    t.translation = InterpTranslation(clip, j, p, options.translation);
    t.scale = clip.has_scales() ? InterpScale(clip, j, p, options.translation) : Vec3::Ones();
  }
}

namespace {

// Frame count of `clip` resampled at `rate`: every k with k / rate <= duration.
int64_t ResampledFrameCount(const Clip& clip, const FrameRate& rate) {
  if (clip.frame_count <= 0) return 0;
  if (clip.rate.is_rational() && rate.is_rational()) {
    const Int128 num = static_cast<Int128>(clip.frame_count - 1) * clip.rate.den * rate.num;
    const Int128 den = static_cast<Int128>(clip.rate.num) * rate.den;
    return static_cast<int64_t>(num / den) + 1;
  }
  return static_cast<int64_t>(std::floor(clip.duration_s() * rate.fps() + 1e-9)) + 1;
}

// Untouched translation tracks stay exactly at rest (filtering a constant is exact only up
// to rounding): copies them from the source.
void KeepRestTranslations(const Clip& clip, Clip& out) {
  if (clip.translation_animated.size() != static_cast<size_t>(clip.joint_count) || clip.frame_count <= 0) return;
  for (int32_t j = 0; j < clip.joint_count; ++j) {
    if (clip.translation_animated[static_cast<size_t>(j)] || !clip.has_translation_track(j)) continue;
    for (int64_t k = 0; k < out.frame_count; ++k) out.translation_key(k, j) = clip.translation(0, j);
  }
}

}  // namespace

Clip ResampleClip(const Clip& clip, const FrameRate& rate, const ResampleOptions& options) {
  Clip out;
  out.name = clip.name;
  out.joint_count = clip.joint_count;
  out.start_time_s = clip.start_time_s;
  out.rate = rate;
  out.frame_time_s = rate.is_rational() ? static_cast<double>(rate.den) / static_cast<double>(rate.num) : 1.0 / rate.fps();
  out.translation_animated = clip.translation_animated;
  const int64_t frames = ResampledFrameCount(clip, rate);
  out.frame_count = frames;
  SizeLike(clip, out);
  const double ratio = clip.frame_time_s > 0 ? out.frame_time_s / clip.frame_time_s : 1.0;  // source frames per target frame
  const bool filter = options.filter && ratio > 1.0 + 1e-12 && clip.frame_count > 2;
  const double sigma = 0.4 * ratio;
  const std::vector<uint8_t> band_limited = filter ? BandLimitedJoints(clip, rate, frames, options) : std::vector<uint8_t>();
  std::vector<Transform> pose;
  Kernel kernel;
  for (int64_t k = 0; k < frames; ++k) {
    const double t = clip.start_time_s + static_cast<double>(k) * out.frame_time_s;
    int64_t src = 0;
    const bool coincident = CoincidentKey(clip, rate, k, src);
    if (filter) {
      const double x = coincident ? static_cast<double>(src) : (t - clip.start_time_s) / clip.frame_time_s;
      MakeKernel(clip, x, sigma, kernel);
      for (int32_t j = 0; j < clip.joint_count; ++j) {
        if (coincident && band_limited[static_cast<size_t>(j)]) {
          SetKey(out, k, j, clip.Local(src, j));
          continue;
        }
        const size_t o = out.index(k, j);
        Vec3 translation;
        Filtered(clip, j, kernel, out.rotations[o], translation, clip.has_scales() ? &out.scales[o] : nullptr);
        if (out.has_translation_track(j)) out.translation_key(k, j) = translation;
      }
      continue;
    }
    if (coincident) {
      for (int32_t j = 0; j < clip.joint_count; ++j) SetKey(out, k, j, clip.Local(src, j));
      continue;
    }
    SampleLocalPose(clip, t, options, pose);
    for (int32_t j = 0; j < clip.joint_count; ++j) SetKey(out, k, j, pose[static_cast<size_t>(j)]);
  }
  KeepRestTranslations(clip, out);
  out.MakeHemisphereContinuous();
  return out;
}

void ScaleTime(Clip& clip, double factor) {
  clip.start_time_s *= factor;
  // A rational source rate scales to a rational rate when one fits (120 fps x 2 -> 60 fps),
  // and then the frame time is that rate's exact value rather than the scaled text value.
  const FrameRate scaled = clip.rate.is_rational() ? DetectFrameRate(factor / clip.rate.fps()) : FrameRate{};
  if (scaled.is_rational()) {
    clip.rate = scaled;
    clip.frame_time_s = static_cast<double>(scaled.den) / static_cast<double>(scaled.num);
  } else {
    clip.frame_time_s *= factor;
    clip.rate = DetectFrameRate(clip.frame_time_s);
  }
}

void CropTime(Clip& clip, double t0_s, double t1_s) {
  const double eps = 1e-9 * clip.frame_time_s;
  const int64_t first = static_cast<int64_t>(std::ceil((t0_s) / clip.frame_time_s - eps / clip.frame_time_s));
  const int64_t last = static_cast<int64_t>(std::floor(t1_s / clip.frame_time_s + 1e-9)) + 1;
  clip.KeepFrames(std::max<int64_t>(first, 0), std::min(last, clip.frame_count));
}

void SampleLocalPoseOrRest(const Skeleton& skeleton, const Clip& clip, double t_s, std::vector<Transform>& out) {
  const size_t joints = static_cast<size_t>(skeleton.joint_count());
  out.resize(joints);
  if (clip.frame_count <= 0) {
    for (size_t j = 0; j < joints; ++j) out[j] = skeleton.rest_local[j];
    return;
  }
  double f = clip.frame_time_s > 0 ? (t_s - clip.start_time_s) / clip.frame_time_s : 0.0;
  if (!std::isfinite(f)) f = 0;
  f = std::clamp(f, 0.0, static_cast<double>(clip.frame_count - 1));
  const int64_t f0 = static_cast<int64_t>(std::floor(f));
  const int64_t f1 = std::min<int64_t>(f0 + 1, clip.frame_count - 1);
  const double a = f - static_cast<double>(f0);
  for (size_t j = 0; j < joints; ++j) {
    const Transform t0 = clip.Local(f0, static_cast<int32_t>(j));
    if (a == 0.0 || f1 == f0) {
      out[j] = t0;
      continue;
    }
    const Transform t1 = clip.Local(f1, static_cast<int32_t>(j));
    Transform t;
    t.translation = (1 - a) * t0.translation + a * t1.translation;
    t.rotation = t0.rotation.slerp(a, t1.rotation).normalized();
    t.scale = (1 - a) * t0.scale + a * t1.scale;
    out[j] = t;
  }
}

}  // namespace mocap
