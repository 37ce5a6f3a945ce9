// SPDX-License-Identifier: MIT
// Loading the suite's modules (base/plugin.h): the build tree's modules are found, and every
// way of not finding one is an error that says what was tried.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <unistd.h>

#include "mocap/base/plugin.h"

namespace mocap {
namespace {

// The drawing module's ABI number (bin/pictures/src/pictures_plugin.h), restated: a change
// there must be seen here. It is the one module every build has.
constexpr uint32_t kPicturesAbi = 1;

TEST(Plugin, BuildTreeModuleLoadsWithItsHeader) {
  std::string error;
  const void* table = LoadPluginTable("pictures", kPicturesAbi, error);
  ASSERT_NE(table, nullptr) << error;
  const auto* header = static_cast<const PluginHeader*>(table);
  EXPECT_EQ(header->abi, kPicturesAbi);
  EXPECT_STREQ(header->version, PluginVersion());
  // Loaded once: the second call gives the same table.
  EXPECT_EQ(LoadPluginTable("pictures", kPicturesAbi, error), table);
}

TEST(Plugin, OtherAbiIsRefused) {
  std::string error;
  EXPECT_EQ(LoadPluginTable("pictures", kPicturesAbi + 7, error), nullptr);
  EXPECT_NE(error.find("ABI 1"), std::string::npos) << error;
  EXPECT_NE(error.find("ABI 8"), std::string::npos) << error;
  // Once loaded under the right number, a caller with another is refused too.
  ASSERT_NE(LoadPluginTable("pictures", kPicturesAbi, error), nullptr) << error;
  error.clear();
  EXPECT_EQ(LoadPluginTable("pictures", kPicturesAbi + 7, error), nullptr);
  EXPECT_NE(error.find("not 8"), std::string::npos) << error;
}

TEST(Plugin, MissingModuleNamesWhatWasTried) {
  std::string error;
  EXPECT_EQ(LoadPluginTable("no_such_module", 1, error), nullptr);
  EXPECT_NE(error.find("mocap_no_such_module.so"), std::string::npos) << error;
  EXPECT_NE(error.find("not there"), std::string::npos) << error;
  EXPECT_NE(error.find("MOCAP_PLUGIN_DIR"), std::string::npos) << error;
}

TEST(Plugin, EnvironmentFolderIsTheOnlyPlaceLooked) {
  const std::filesystem::path empty = std::filesystem::temp_directory_path() / ("mocap_plugin_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(empty);
  ::setenv("MOCAP_PLUGIN_DIR", empty.c_str(), 1);
  std::string error;
  const void* table = LoadPluginTable("pictures", kPicturesAbi, error);
  ::unsetenv("MOCAP_PLUGIN_DIR");
  EXPECT_EQ(table, nullptr);
  EXPECT_NE(error.find((empty / "mocap_pictures.so").string() + ": not there"), std::string::npos) << error;
  EXPECT_EQ(error.find("\n  ", error.find("not there")), std::string::npos) << "only one folder: " << error;
  // A failure is not remembered: without the variable the build tree's module loads.
  error.clear();
  EXPECT_NE(LoadPluginTable("pictures", kPicturesAbi, error), nullptr) << error;
  std::filesystem::remove_all(empty);
}

}  // namespace
}  // namespace mocap
