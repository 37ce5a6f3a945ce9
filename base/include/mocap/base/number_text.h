// SPDX-License-Identifier: MIT
// Numbers in messages and documents: the shortest text that reads back to the same double
// ("0.1", "1e-07"), locale-independent; and number tokens of text formats read back.
#pragma once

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

}  // namespace mocap
