// SPDX-License-Identifier: MIT
// Loading the shared skeletons and motions the retarget tests use.
#pragma once

#include <gtest/gtest.h>

#include <optional>
#include <string>

#include "mocap/formats/makehuman.h"
#include "mocap/formats/motion_io.h"
#include "test_data.h"

namespace mocap::test {

inline std::optional<Motion> LoadShared(const std::string& relative) {
  const std::string path = (SharedData() / relative).string();
  formats::LoadOptions options;
  auto r = formats::LoadMotion(path, options);
  if (!r.value) {
    for (const auto& d : r.diagnostics.items()) ADD_FAILURE() << relative << ": " << d.message;
    return std::nullopt;
  }
  return std::move(r.value->motion);
}

inline std::optional<Skeleton> LoadMakeHumanSkeleton() {
  const auto paths = formats::MakeHumanFolderPaths((SharedData() / "body_models/makehuman").string());
  auto r = formats::LoadMakeHuman(paths, formats::MakeHumanOptions{});
  if (!r.value) {
    for (const auto& d : r.diagnostics.items()) ADD_FAILURE() << "makehuman: " << d.message;
    return std::nullopt;
  }
  return std::move(r.value->skeleton);
}

}  // namespace mocap::test
