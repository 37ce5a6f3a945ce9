// SPDX-License-Identifier: MIT
// The table of the loadable module mocap_pictures.so (mocap/base/plugin.h): the drawing, which
// needs cairo. Private to the library: the program's DrawPlot and DrawContactSheet
// (pictures_host.cpp) load the module on the first picture, so that commands that draw nothing
// do not load cairo with its X11, xcb, fontconfig and freetype (4.5 ms of every start on a
// 2-core VM).
#pragma once

#include <string>

#include "mocap/base/plugin.h"
#include "mocap/pictures/contact_sheet.h"
#include "mocap/pictures/plot.h"

namespace mocap::pictures {

inline constexpr uint32_t kPicturesPluginAbi = 1;

struct PicturesPluginTable {
  PluginHeader header;
  bool (*draw_plot)(const PlotSpec& spec, PlotLayout& layout, std::string& png, std::string& error);
  bool (*draw_contact_sheet)(const SheetSpec& spec, std::string& png, std::string& error, SheetProjection* projection);
};

}  // namespace mocap::pictures
