// SPDX-License-Identifier: MIT
// The program's side of the drawing module (pictures_plugin.h).
#include "pictures_plugin.h"

namespace mocap::pictures {
namespace {

const PicturesPluginTable* Table(std::string& error) {
  std::string why;
  const void* table = LoadPluginTable("pictures", kPicturesPluginAbi, why);
  if (!table) error = "drawing (cairo) is not available: " + why;
  return static_cast<const PicturesPluginTable*>(table);
}

}  // namespace

bool DrawPlot(const PlotSpec& spec, PlotLayout& layout, std::string& png, std::string& error) {
  const PicturesPluginTable* table = Table(error);
  return table && table->draw_plot(spec, layout, png, error);
}

bool DrawContactSheet(const SheetSpec& spec, std::string& png, std::string& error, SheetProjection* projection) {
  const PicturesPluginTable* table = Table(error);
  return table && table->draw_contact_sheet(spec, png, error, projection);
}

}  // namespace mocap::pictures
