// SPDX-License-Identifier: MIT
// The parts of the contact sheet that draw nothing, in the program and in the module alike.
#include <algorithm>
#include <cmath>

#include "mocap/pictures/contact_sheet.h"

namespace mocap::pictures {

std::optional<View> ParseView(std::string_view name) {
  if (name == "front") return View::kFront;
  if (name == "side") return View::kSide;
  if (name == "top") return View::kTop;
  if (name == "persp") return View::kPersp;
  return std::nullopt;
}

SheetLayout SheetGrid(size_t cell_count, int cell_px) {
  SheetLayout l;
  l.columns = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(cell_count)))));
  l.rows = std::max(1, static_cast<int>((cell_count + static_cast<size_t>(l.columns) - 1) / static_cast<size_t>(l.columns)));
  l.cell_px = cell_px;
  l.caption_px = std::clamp(cell_px / 12, 12, 24);
  return l;
}

}  // namespace mocap::pictures
