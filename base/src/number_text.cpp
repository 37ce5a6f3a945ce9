// SPDX-License-Identifier: MIT
#include "mocap/base/number_text.h"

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

}  // namespace mocap
