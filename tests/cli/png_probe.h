// SPDX-License-Identifier: MIT
// Reading the CLI's pictures in tests: PNGs decoded with stb_image (not cairo, which wrote
// them), the colours the plot and the preview draw with, and the plot's axes as `plot --json`
// reports them.
#pragma once

#include <stb_image.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cli_run.h"

namespace mocap::test {

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;

  const uint8_t* at(int x, int y) const {
    return &rgb[3 * (static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x))];
  }
};

inline std::optional<Image> LoadPng(const std::filesystem::path& path) {
  Image image;
  int channels = 0;
  stbi_uc* pixels = stbi_load(path.c_str(), &image.width, &image.height, &channels, 3);
  if (pixels == nullptr) return std::nullopt;
  image.rgb.assign(pixels, pixels + 3 * static_cast<size_t>(image.width) * static_cast<size_t>(image.height));
  stbi_image_free(pixels);
  return image;
}

// The blue of the z curve (plot) and of the bones (preview), antialiased edges included; the red
// of the joints (preview).
inline bool Blue(const uint8_t* p) { return p[2] > p[0] + 60 && p[2] > p[1] + 40; }
inline bool Red(const uint8_t* p) { return p[0] > p[1] + 60 && p[0] > p[2] + 60; }
inline bool Dark(const uint8_t* p) { return p[0] < 80 && p[1] < 80 && p[2] < 80; }

// The plot's geometry as `plot --json` reports it.
struct Axes {
  double left = 0, top = 0, right = 0, bottom = 0, x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  double Px(double x) const { return left + (x - x_min) / (x_max - x_min) * (right - left); }
  double Py(double y) const { return bottom - (y - y_min) / (y_max - y_min) * (bottom - top); }
};

inline Axes ParseAxes(const std::string& json_text) {
  const auto j = ParseJson(json_text);
  Axes a;
  if (j.is_discarded()) return a;
  a.left = j["plot_area"]["left"];
  a.top = j["plot_area"]["top"];
  a.right = j["plot_area"]["right"];
  a.bottom = j["plot_area"]["bottom"];
  a.x_min = j["x_range"][0];
  a.x_max = j["x_range"][1];
  a.y_min = j["y_range"][0];
  a.y_max = j["y_range"][1];
  return a;
}

// Whether a pixel within `radius` of (x, y) satisfies `test`.
template <class Test>
bool Near(const Image& image, double x, double y, int radius, Test test) {
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      const int px = static_cast<int>(std::lround(x)) + dx, py = static_cast<int>(std::lround(y)) + dy;
      if (px >= 0 && py >= 0 && px < image.width && py < image.height && test(image.at(px, py))) return true;
    }
  }
  return false;
}

}  // namespace mocap::test
