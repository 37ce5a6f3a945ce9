// SPDX-License-Identifier: MIT
// The parts of the suite built as loadable modules: those whose libraries cost most to load at
// process start (Assimp, cairo, OpenEXR: 8.7 ms of an 18-20 ms start on a 2-core VM), so that a
// command that does not use them does not pay for them. A module is loaded once, on first use,
// and stays loaded.
//
// A module named NAME is the file `mocap_NAME.so`; it exports the C function
// `const void* mocap_plugin_NAME(void)` returning its table of entry points, whose first member
// is a PluginHeader. It is looked for in the folder named by the environment variable
// MOCAP_PLUGIN_DIR alone when that is set, else, in this order, in:
//  1. `../lib/mocap` beside the running program (/proc/self/exe); the folder of the shared
//     object that holds this code (the Python extension) and `../lib/mocap`, `../../lib/mocap`
//     from there;
//  2. the build tree's module folder, then the install prefix's (both fixed at build time).
// The first file found that loads is taken; one whose header does not match the caller's ABI
// number and version is refused with a message naming both.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "mocap/base/diagnostics.h"

namespace mocap {

struct PluginHeader {
  uint32_t abi;         // bumped whenever a table's layout or an entry's signature changes
  const char* version;  // the suite's version the module was built with
};

// The table of module `name`, whose header must carry `abi`; nullptr with `error` saying what
// was tried and why it failed. Thread-safe; a failure is not cached (the next call retries).
const void* LoadPluginTable(const char* name, uint32_t abi, std::string& error);

// The same for a command on `path`: a failure is an I/O error there in `diagnostics`, "WHAT is
// not available: " and what was tried (WHAT: "Assimp support", ...).
const void* LoadPluginTable(const char* name, uint32_t abi, std::string_view what, const std::string& path,
                            Diagnostics& diagnostics);

// The version string modules are checked against (the project version).
const char* PluginVersion();

}  // namespace mocap

// Exports a module's table getter: MOCAP_PLUGIN_ENTRY(assimp) { return &kTable; }
#define MOCAP_PLUGIN_ENTRY(name) extern "C" __attribute__((visibility("default"))) const void* mocap_plugin_##name()
