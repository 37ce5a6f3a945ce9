// SPDX-License-Identifier: MIT
// The cairo surface the pictures draw on (private to the library): an RGB image with a white
// background, a few text helpers and the encoding to PNG bytes.
#pragma once

#include <cairo.h>

#include <string>
#include <string_view>

#include "mocap/pictures/rgb.h"

namespace mocap::pictures {

class Canvas {
 public:
  Canvas(int width, int height);  // white; check ok() before drawing
  ~Canvas();
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;

  bool ok() const;
  cairo_t* cr() const { return cr_; }
  void SetColor(const Rgb& color) const { cairo_set_source_rgb(cr_, color.r, color.g, color.b); }

  // Text in the sans face at `size_px`; (x, y) is the anchor, placed by ax/ay in [0, 1] on the
  // text's box (0, 0: top-left; 0.5, 1: bottom centre).
  void Text(std::string_view text, double x, double y, double size_px, double ax = 0, double ay = 0) const;
  double TextWidth(std::string_view text, double size_px) const;

  // The picture as PNG bytes; false with `error` when cairo failed anywhere.
  bool EncodePng(std::string& png, std::string& error) const;

 private:
  cairo_surface_t* surface_ = nullptr;
  cairo_t* cr_ = nullptr;
};

}  // namespace mocap::pictures
