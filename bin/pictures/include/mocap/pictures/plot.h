// SPDX-License-Identifier: MIT
// A line plot of curves over a common x axis (time), as a PNG: axes with tick values and labels,
// a title, and a legend right of the plot area naming every curve.
#pragma once

#include <string>
#include <vector>

#include "mocap/pictures/rgb.h"

namespace mocap::pictures {

struct Curve {
  std::string label;  // the legend's text
  std::vector<double> x, y;  // one point per sample, same length; drawn as a polyline
  Rgb color;
  bool dashed = false;
};

struct PlotSpec {
  std::string title, x_label, y_label;
  int width = 960, height = 540;  // pixels of the whole picture
  std::vector<Curve> curves;
};

// Where the data went: the plot area in pixels (x to the right, y down, from the picture's
// top-left corner) and the axis values at its edges, x_min at `left`, y_min at `bottom`.
struct PlotLayout {
  double left = 0, top = 0, right = 0, bottom = 0;
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;
};

// Draws `spec` into `png` (the PNG file's bytes). The axis ranges are the data's extent (y:
// widened by 3% each way, off the frame) widened to whole tick steps (1, 2 or 5 times a power of
// ten, 4 to 10 ticks); a constant curve gets a range of one step either side. False with
// `error` when cairo fails (a picture too large).
bool DrawPlot(const PlotSpec& spec, PlotLayout& layout, std::string& png, std::string& error);

}  // namespace mocap::pictures
