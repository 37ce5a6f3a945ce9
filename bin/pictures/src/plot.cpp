// SPDX-License-Identifier: MIT
#include "mocap/pictures/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "canvas.h"

namespace mocap::pictures {
namespace {

constexpr double kFontPx = 13;
constexpr double kTitlePx = 16;
constexpr Rgb kInk{0.1, 0.1, 0.1};
constexpr Rgb kGrid{0.88, 0.88, 0.88};

// Ticks of an axis: the range widened to whole steps of 1, 2 or 5 times a power of ten.
struct Ticks {
  double min = 0, max = 1, step = 1;
};

Ticks NiceTicks(double lo, double hi) {
  if (!(hi > lo)) {  // constant (or no) data: one unit-ish step either side
    const double mag = std::abs(lo) > 0 ? std::pow(10.0, std::floor(std::log10(std::abs(lo)))) : 1.0;
    lo -= mag;
    hi += mag;
  }
  const double raw = (hi - lo) / 6.0;
  const int exponent = static_cast<int>(std::floor(std::log10(raw)));
  // k * m * 10^exponent, dividing by 10^-exponent for small steps: 12 / 10 is the double
  // nearest 1.2, where 12 * 0.1 is not.
  const auto value = [exponent](double k) {
    return exponent >= 0 ? k * std::pow(10.0, exponent) : k / std::pow(10.0, -exponent);
  };
  double m = 10;
  for (double candidate : {1.0, 2.0, 5.0}) {
    if (value(candidate) >= raw) {
      m = candidate;
      break;
    }
  }
  const double step = value(m);
  return {value(m * std::floor(lo / step + 1e-9)), value(m * std::ceil(hi / step - 1e-9)), step};
}

std::string TickText(double value, double step) {
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, std::abs(value) < step * 1e-6 ? 0.0 : value);
  return text;
}

void Extent(const std::vector<Curve>& curves, bool x, double& lo, double& hi) {
  lo = std::numeric_limits<double>::infinity();
  hi = -lo;
  for (const Curve& c : curves) {
    for (double v : x ? c.x : c.y) {
      if (!std::isfinite(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  if (lo > hi) lo = hi = 0;
}

// Data to pixels.
double Px(const PlotLayout& l, double x) { return l.left + (x - l.x_min) / (l.x_max - l.x_min) * (l.right - l.left); }
double Py(const PlotLayout& l, double y) { return l.bottom - (y - l.y_min) / (l.y_max - l.y_min) * (l.bottom - l.top); }

void DrawAxes(const Canvas& canvas, const PlotLayout& l, const Ticks& xt, const Ticks& yt) {
  cairo_t* cr = canvas.cr();
  cairo_set_line_width(cr, 1);
  const int nx = static_cast<int>(std::lround((xt.max - xt.min) / xt.step));
  const int ny = static_cast<int>(std::lround((yt.max - yt.min) / yt.step));
  for (int i = 0; i <= nx; ++i) {
    const double x = std::round(Px(l, xt.min + i * xt.step)) + 0.5;
    canvas.SetColor(kGrid);
    cairo_move_to(cr, x, l.top);
    cairo_line_to(cr, x, l.bottom);
    cairo_stroke(cr);
    canvas.SetColor(kInk);
    canvas.Text(TickText(xt.min + i * xt.step, xt.step), x, l.bottom + 4, kFontPx, 0.5, 0);
  }
  for (int i = 0; i <= ny; ++i) {
    const double y = std::round(Py(l, yt.min + i * yt.step)) + 0.5;
    canvas.SetColor(kGrid);
    cairo_move_to(cr, l.left, y);
    cairo_line_to(cr, l.right, y);
    cairo_stroke(cr);
    canvas.SetColor(kInk);
    canvas.Text(TickText(yt.min + i * yt.step, yt.step), l.left - 5, y, kFontPx, 1, 0.5);
  }
  canvas.SetColor(kInk);
  cairo_rectangle(cr, l.left + 0.5, l.top + 0.5, l.right - l.left - 1, l.bottom - l.top - 1);
  cairo_stroke(cr);
}

void DrawCurves(const Canvas& canvas, const PlotLayout& l, const std::vector<Curve>& curves) {
  cairo_t* cr = canvas.cr();
  cairo_save(cr);
  cairo_rectangle(cr, l.left, l.top, l.right - l.left, l.bottom - l.top);
  cairo_clip(cr);
  cairo_set_line_width(cr, 2);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  const double dash[] = {7, 5};
  for (const Curve& c : curves) {
    canvas.SetColor(c.color);
    cairo_set_dash(cr, dash, c.dashed ? 2 : 0, 0);
    bool pen_down = false;
    for (size_t i = 0; i < c.x.size() && i < c.y.size(); ++i) {
      if (!std::isfinite(c.x[i]) || !std::isfinite(c.y[i])) {  // a gap, not a line through it
        pen_down = false;
        continue;
      }
      const double x = Px(l, c.x[i]), y = Py(l, c.y[i]);
      if (pen_down) {
        cairo_line_to(cr, x, y);
      } else {
        cairo_move_to(cr, x, y);
      }
      pen_down = true;
    }
    if (c.x.size() == 1 && pen_down) cairo_arc(cr, Px(l, c.x[0]), Py(l, c.y[0]), 2, 0, 2 * M_PI);  // one frame: a dot
    cairo_stroke(cr);
  }
  cairo_restore(cr);
}

void DrawLegend(const Canvas& canvas, const PlotLayout& l, const std::vector<Curve>& curves) {
  cairo_t* cr = canvas.cr();
  const double x = l.right + 16, row = kFontPx * 1.6;
  const double dash[] = {7, 5};
  for (size_t i = 0; i < curves.size(); ++i) {
    const double y = l.top + 8 + row * static_cast<double>(i) + row / 2;
    canvas.SetColor(curves[i].color);
    cairo_set_line_width(cr, 2);
    cairo_set_dash(cr, dash, curves[i].dashed ? 2 : 0, 0);
    cairo_move_to(cr, x, y);
    cairo_line_to(cr, x + 30, y);
    cairo_stroke(cr);
    canvas.SetColor(kInk);
    canvas.Text(curves[i].label, x + 38, y, kFontPx, 0, 0.5);
  }
  cairo_set_dash(cr, nullptr, 0, 0);
}

}  // namespace

bool DrawPlot(const PlotSpec& spec, PlotLayout& layout, std::string& png, std::string& error) {
  Canvas canvas(spec.width, spec.height);
  if (!canvas.ok()) return canvas.EncodePng(png, error);
  double legend_width = 0;
  for (const Curve& c : spec.curves) legend_width = std::max(legend_width, canvas.TextWidth(c.label, kFontPx));
  // Room for tick values and the axis labels left and below, the title above, the legend right
  // (at most half of the picture).
  const double right_margin = std::min(0.5 * spec.width, 16 + 38 + legend_width + 12);
  layout.left = std::round(std::min(0.3 * spec.width, 78.0));
  layout.top = std::round(std::min(0.2 * spec.height, 40.0));
  layout.right = std::round(std::max(layout.left + 1, spec.width - right_margin));
  layout.bottom = std::round(std::max(layout.top + 1, spec.height - std::min(0.25 * spec.height, 52.0)));
  double lo = 0, hi = 0;
  Extent(spec.curves, true, lo, hi);
  const Ticks xt = NiceTicks(lo, hi);
  Extent(spec.curves, false, lo, hi);
  // Values off the frame: a curve at a whole tick (a quaternion's w = 1) would hide under it.
  const double pad = 0.03 * (hi - lo);
  const Ticks yt = NiceTicks(lo - pad, hi + pad);
  layout.x_min = xt.min;
  layout.x_max = xt.max;
  layout.y_min = yt.min;
  layout.y_max = yt.max;

  DrawAxes(canvas, layout, xt, yt);
  DrawCurves(canvas, layout, spec.curves);
  DrawLegend(canvas, layout, spec.curves);
  canvas.SetColor(kInk);
  canvas.Text(spec.title, 0.5 * (layout.left + layout.right), 0.5 * layout.top, kTitlePx, 0.5, 0.5);
  canvas.Text(spec.x_label, 0.5 * (layout.left + layout.right), spec.height - 6, kFontPx, 0.5, 1);
  cairo_t* cr = canvas.cr();
  cairo_save(cr);
  cairo_translate(cr, 14, 0.5 * (layout.top + layout.bottom));
  cairo_rotate(cr, -M_PI / 2);
  canvas.Text(spec.y_label, 0, 0, kFontPx, 0.5, 0.5);
  cairo_restore(cr);
  return canvas.EncodePng(png, error);
}

}  // namespace mocap::pictures
