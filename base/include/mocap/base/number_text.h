// SPDX-License-Identifier: MIT
// Numbers in messages and documents: the shortest text that reads back to the same double
// ("0.1", "1e-07"), locale-independent; and number tokens of text formats read back.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>

namespace mocap {

std::string ShortestText(double value);
// Appends ShortestText(value) to `out`.
void AppendShortest(std::string& out, double value);

// A whole token as a decimal number, correctly rounded, locale-independent (fast_float): an
// optional sign ('+' too), digits with an optional '.', an optional exponent. "inf", "nan" and
// values beyond the type's range (read as +-inf) are returned as such: callers that need finite
// values check. Nullopt for anything else, including trailing bytes.
std::optional<double> ParseDecimal(std::string_view token);
// The same for float32 values (rounded once, from the text).
std::optional<float> ParseDecimalFloat(std::string_view token);

// Fast path for the plain decimals that fill motion data ("-12.3456") at `p`: with at most 15
// digits the mantissa and the power of ten are exact doubles, so one IEEE division gives the
// correctly rounded value (Clinger), identical to ParseDecimal's. Returns the end of the number
// (callers check what follows it), or nullptr when the text needs the general parser (no
// digits, an exponent, more than 15 digits, a '+').
inline const char* ParsePlainDecimal(const char* p, const char* end, double& out) {
  static constexpr double kPow10[] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};
  const bool negative = p < end && *p == '-';
  if (negative) ++p;
  uint64_t mantissa = 0;
  const char* digits_begin = p;
  while (p < end && static_cast<unsigned>(*p - '0') < 10u) mantissa = mantissa * 10 + static_cast<unsigned>(*p++ - '0');
  ptrdiff_t digits = p - digits_begin;
  ptrdiff_t fraction = 0;
  if (p < end && *p == '.') {
    const char* fraction_begin = ++p;
    if constexpr (std::endian::native == std::endian::little) {
      // Four fraction digits at once (motion values have four or more): per byte b, b + 0x46
      // and b - 0x30 both stay below 0x80 exactly for '0'..'9' (a carry or borrow between bytes
      // only starts at a byte that fails); then adjacent digits pair up (d0 * 10 + d1 in bytes
      // 0 and 2) and the two pairs combine.
      if (end - p >= 4) {
        uint32_t four;
        std::memcpy(&four, p, 4);
        if ((((four + 0x46464646u) | (four - 0x30303030u)) & 0x80808080u) == 0) {
          four -= 0x30303030u;
          four = four * 10 + (four >> 8);
          mantissa = mantissa * 10000 + (four & 0xFF) * 100 + ((four >> 16) & 0xFF);
          p += 4;
        }
      }
    }
    while (p < end && static_cast<unsigned>(*p - '0') < 10u) mantissa = mantissa * 10 + static_cast<unsigned>(*p++ - '0');
    fraction = p - fraction_begin;
    digits += fraction;
  }
  if (digits == 0 || digits > 15 || (p < end && (*p == 'e' || *p == 'E'))) return nullptr;
  double v = static_cast<double>(mantissa);
  if (fraction) v /= kPow10[fraction];
  out = negative ? -v : v;
  return p;
}

}  // namespace mocap
