// SPDX-License-Identifier: MIT
// Frame rate as an exact rational when one fits the given frame time, else the double.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace mocap {

struct FrameRate {
  int64_t num = 0;  // frames ...
  int64_t den = 1;  // ... per den seconds: fps = num / den. num == 0: not rational (see fps_value)
  double fps_value = 0.0;  // always set: num/den when rational, else 1 / frame_time

  bool is_rational() const { return num > 0; }
  double fps() const { return is_rational() ? static_cast<double>(num) / static_cast<double>(den) : fps_value; }
  double frame_time_s() const { return 1.0 / fps(); }
  std::string ToString() const;  // "120", "30000/1001", or the double

  static FrameRate Rational(int64_t num, int64_t den);
  static FrameRate FromFps(double fps);
};

// Detects the rational rate behind a frame time. `text` is the frame time as written (may be
// empty): a candidate matches when it rounds to the written digits (within half a unit of the
// last written decimal) or lies within 1e-6 relative of the value. Candidates: the film/video
// rates (24000/1001, 30000/1001, 60000/1001, 120000/1001) and integer rates 1..1000, closest
// first. Examples: "0.0083333" -> 120, "0.0333333" -> 30, "0.041708" -> 24000/1001.
FrameRate DetectFrameRate(double frame_time_s, std::string_view text = {});

// Parses "30", "29.97", "30000/1001". nullopt on bad syntax or a non-positive value.
std::optional<FrameRate> ParseFrameRate(std::string_view text);

}  // namespace mocap
