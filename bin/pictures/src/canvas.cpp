// SPDX-License-Identifier: MIT
#include "canvas.h"

namespace mocap::pictures {

Canvas::Canvas(int width, int height) {
  surface_ = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
  cr_ = cairo_create(surface_);
  cairo_set_source_rgb(cr_, 1, 1, 1);
  cairo_paint(cr_);
  cairo_select_font_face(cr_, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
}

Canvas::~Canvas() {
  cairo_destroy(cr_);
  cairo_surface_destroy(surface_);
}

bool Canvas::ok() const {
  return cairo_surface_status(surface_) == CAIRO_STATUS_SUCCESS && cairo_status(cr_) == CAIRO_STATUS_SUCCESS;
}

void Canvas::Text(std::string_view text, double x, double y, double size_px, double ax, double ay) const {
  const std::string s(text);
  cairo_set_font_size(cr_, size_px);
  cairo_text_extents_t e;
  cairo_text_extents(cr_, s.c_str(), &e);
  // The box is the advance width by the font size (baseline at 0.8 of it): texts of one size
  // line up whatever their letters.
  cairo_move_to(cr_, x - ax * e.x_advance, y + (0.8 - ay) * size_px);  // ascent ~0.8, descent ~0.2
  cairo_show_text(cr_, s.c_str());
}

double Canvas::TextWidth(std::string_view text, double size_px) const {
  const std::string s(text);
  cairo_set_font_size(cr_, size_px);
  cairo_text_extents_t e;
  cairo_text_extents(cr_, s.c_str(), &e);
  return e.x_advance;
}

namespace {

cairo_status_t AppendBytes(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

bool Canvas::EncodePng(std::string& png, std::string& error) const {
  if (!ok()) {
    error = std::string("cairo: ") + cairo_status_to_string(cairo_surface_status(surface_) != CAIRO_STATUS_SUCCESS
                                                                  ? cairo_surface_status(surface_)
                                                                  : cairo_status(cr_));
    return false;
  }
  cairo_surface_flush(surface_);
  png.clear();
  const cairo_status_t status = cairo_surface_write_to_png_stream(surface_, AppendBytes, &png);
  if (status != CAIRO_STATUS_SUCCESS) {
    error = std::string("cairo: ") + cairo_status_to_string(status);
    return false;
  }
  return true;
}

}  // namespace mocap::pictures
