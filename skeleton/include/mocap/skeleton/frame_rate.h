// SPDX-License-Identifier: MIT
// Frame rate as an exact rational when one fits the given frame time, else the double.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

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

// A uniform time grid behind a set of key times: key i lies at start_s + k_i * step_s.
struct KeyGrid {
  double start_s = 0;  // the earliest key
  // The earliest grid time that is not negative: 0 when the grid passes through 0 s (keys
  // written at k * frame time), so a clip sampled from there on hits every key.
  double origin_s = 0;
  double step_s = 0;   // estimated in double from the keys
  FrameRate rate;      // rational when a candidate rate's grid reproduces every key too, else 1 / step_s
  double tolerance_s = 0;  // how far a key may lie from its grid time (4uT, below)
};

// Finds the grid when every time in `times` (the keys of all tracks together, any order,
// repeats allowed) lies on one uniform grid from the earliest key, each within the precision
// the times were stored with: |t| * `relative_precision` (2^-24 for float32 times rounded to
// nearest). The tolerance is derived from that bound: with stored keys within u|t| (u =
// relative_precision, T = the largest |t|) of their exact grid times, the step estimated from
// the first and a later key predicts grid time k within 2uT, so a key on the grid lies within
// 3uT of its prediction; 4uT leaves room for the double arithmetic. nullopt when fewer than two
// distinct times, when the step is not above twice that tolerance (not resolvable), or when
// some key is off the grid.
std::optional<KeyGrid> DetectKeyGrid(std::vector<double> times, double relative_precision);

// Parses "30", "29.97", "30000/1001". nullopt on bad syntax or a non-positive value.
std::optional<FrameRate> ParseFrameRate(std::string_view text);

}  // namespace mocap
