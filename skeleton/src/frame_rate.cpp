// SPDX-License-Identifier: MIT
#include "mocap/skeleton/frame_rate.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numeric>

namespace mocap {
namespace {

// Half a unit of the last written decimal of a plain decimal number ("0.0083333" -> 5e-8).
double HalfUlpOfText(std::string_view text) {
  const size_t dot = text.find('.');
  if (dot == std::string_view::npos || text.find_first_of("eE") != std::string_view::npos) return 0.0;
  size_t decimals = 0;
  for (size_t i = dot + 1; i < text.size() && text[i] >= '0' && text[i] <= '9'; ++i) ++decimals;
  return 0.5 * std::pow(10.0, -static_cast<double>(decimals));
}

}  // namespace

FrameRate FrameRate::Rational(int64_t num, int64_t den) {
  const int64_t g = std::gcd(num, den);
  FrameRate r;
  r.num = num / g;
  r.den = den / g;
  r.fps_value = static_cast<double>(r.num) / static_cast<double>(r.den);
  return r;
}

FrameRate FrameRate::FromFps(double fps) {
  FrameRate r;
  r.fps_value = fps;
  return r;
}

std::string FrameRate::ToString() const {
  if (is_rational()) {
    return den == 1 ? std::to_string(num) : std::to_string(num) + "/" + std::to_string(den);
  }
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, fps_value);
  return std::string(buf, res.ptr);
}

FrameRate DetectFrameRate(double frame_time_s, std::string_view text) {
  if (!(frame_time_s > 0.0) || !std::isfinite(frame_time_s)) return FrameRate::FromFps(0.0);
  const double tolerance = std::max(1e-6 * frame_time_s, HalfUlpOfText(text) * (1.0 + 1e-9));
  struct Candidate {
    int64_t num, den;
  };
  int64_t best_num = 0, best_den = 1;
  double best_error = tolerance;
  auto consider = [&](int64_t num, int64_t den) {
    const double t = static_cast<double>(den) / static_cast<double>(num);
    const double err = std::abs(t - frame_time_s);
    if (err <= best_error) {
      // Prefer exact integer rates on ties (<=) only when strictly closer, film rates first.
      if (err < best_error || best_num == 0) {
        best_error = err;
        best_num = num;
        best_den = den;
      }
    }
  };
  for (const Candidate c : {Candidate{24000, 1001}, Candidate{30000, 1001}, Candidate{60000, 1001},
                            Candidate{120000, 1001}, Candidate{48000, 1001}}) {
    consider(c.num, c.den);
  }
  for (int64_t fps = 1; fps <= 1000; ++fps) consider(fps, 1);
  if (best_num == 0) return FrameRate::FromFps(1.0 / frame_time_s);
  return FrameRate::Rational(best_num, best_den);
}

namespace {

// Whether every time lies within `tolerance` of start + k * step (k = the nearest grid index).
bool OnGrid(const std::vector<double>& times, double start, double step, double tolerance) {
  for (double t : times) {
    const double k = std::round((t - start) / step);
    if (std::abs(t - (start + k * step)) > tolerance) return false;
  }
  return true;
}

}  // namespace

std::optional<KeyGrid> DetectKeyGrid(std::vector<double> times, double relative_precision) {
  // Before sorting: a NaN would break the ordering std::sort relies on.
  if (times.size() < 2 || !std::all_of(times.begin(), times.end(), [](double t) { return std::isfinite(t); })) {
    return std::nullopt;
  }
  std::sort(times.begin(), times.end());
  const double largest = std::max(std::abs(times.front()), std::abs(times.back()));
  const double tolerance = 4 * relative_precision * largest;
  const double start = times.front();
  // First guess: the smallest gap between distinct grid times (gaps within the tolerance are
  // one time stored twice). It is only precise near small times, so the step is refined key by
  // key over the growing span (start, t], whose stored error stays within 2uT.
  double step = INFINITY;
  for (size_t i = 1; i < times.size(); ++i) {
    if (times[i] - times[i - 1] > tolerance) step = std::min(step, times[i] - times[i - 1]);
  }
  if (!std::isfinite(step) || step <= 2 * tolerance) return std::nullopt;
  for (double t : times) {
    const double k = std::round((t - start) / step);
    if (k >= 1) step = (t - start) / k;
  }
  if (!(step > 2 * tolerance) || !OnGrid(times, start, step, tolerance)) return std::nullopt;
  KeyGrid grid;
  grid.start_s = start;
  grid.step_s = step;
  grid.tolerance_s = tolerance;
  double offset = start - std::round(start / step) * step;
  if (std::abs(offset) <= tolerance) offset = 0;
  grid.origin_s = offset < 0 ? offset + step : offset;
  const FrameRate candidate = DetectFrameRate(step);
  const bool exact = candidate.is_rational() && OnGrid(times, start, candidate.frame_time_s(), tolerance);
  grid.rate = exact ? candidate : FrameRate::FromFps(1.0 / step);
  return grid;
}

std::optional<FrameRate> ParseFrameRate(std::string_view text) {
  auto parse_int = [](std::string_view s, int64_t& v) {
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    return ec == std::errc() && p == s.data() + s.size() && v > 0;
  };
  const size_t slash = text.find('/');
  if (slash != std::string_view::npos) {
    int64_t num = 0, den = 0;
    if (!parse_int(text.substr(0, slash), num) || !parse_int(text.substr(slash + 1), den)) return std::nullopt;
    return FrameRate::Rational(num, den);
  }
  int64_t whole = 0;
  if (parse_int(text, whole)) return FrameRate::Rational(whole, 1);
  double fps = 0;
  auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), fps);
  if (ec != std::errc() || p != text.data() + text.size() || !(fps > 0) || !std::isfinite(fps)) return std::nullopt;
  // 29.97 and friends mean the NTSC rates.
  for (int64_t n : {24000, 30000, 60000, 120000}) {
    if (std::abs(fps - static_cast<double>(n) / 1001.0) < 0.006) return FrameRate::Rational(n, 1001);
  }
  return FrameRate::FromFps(fps);
}

}  // namespace mocap
