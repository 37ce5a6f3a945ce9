// SPDX-License-Identifier: MIT
#include "mocap/base/number_text.h"

#include <fast_float/fast_float.h>

#include <charconv>

namespace mocap {

void AppendShortest(std::string& out, double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

std::string ShortestText(double value) {
  std::string out;
  AppendShortest(out, value);
  return out;
}

namespace {

template <class T>
std::optional<T> ParseToken(std::string_view token) {
  const char* first = token.data();
  const char* last = first + token.size();
  if (first != last && *first == '+') {
    ++first;  // fast_float takes '-' only
    if (first == last || *first == '-' || *first == '+') return std::nullopt;
  }
  if (first == last) return std::nullopt;
  T value = 0;
  const auto result = fast_float::from_chars(first, last, value);
  if (result.ec != std::errc() || result.ptr != last) return std::nullopt;
  return value;
}

}  // namespace

std::optional<double> ParseDecimal(std::string_view token) { return ParseToken<double>(token); }
std::optional<float> ParseDecimalFloat(std::string_view token) { return ParseToken<float>(token); }

}  // namespace mocap
