// SPDX-License-Identifier: MIT
// Numbers in messages and documents: the shortest text that reads back to the same double
// ("0.1", "1e-07"), locale-independent.
#pragma once

#include <string>

namespace mocap {

std::string ShortestText(double value);
// Appends ShortestText(value) to `out`.
void AppendShortest(std::string& out, double value);

}  // namespace mocap
