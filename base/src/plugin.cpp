// SPDX-License-Identifier: MIT
#include "mocap/base/plugin.h"

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <system_error>
#include <vector>

#include <dlfcn.h>

namespace mocap {
namespace {

namespace fs = std::filesystem;

// The folders to look in, in order (see plugin.h), without repeats.
std::vector<fs::path> SearchFolders() {
  std::vector<fs::path> folders;
  auto add = [&](const fs::path& p) {
    if (p.empty()) return;
    std::error_code ec;
    const fs::path normal = fs::weakly_canonical(p, ec);
    const fs::path& use = ec ? p : normal;
    for (const fs::path& f : folders)
      if (f == use) return;
    folders.push_back(use);
  };
  if (const char* env = std::getenv("MOCAP_PLUGIN_DIR"); env && *env) {
    add(env);
    return folders;
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) add(exe.parent_path() / ".." / "lib" / "mocap");
  Dl_info info{};
  if (::dladdr(reinterpret_cast<const void*>(&SearchFolders), &info) != 0 && info.dli_fname && *info.dli_fname) {
    const fs::path self = fs::absolute(info.dli_fname, ec);
    if (!ec) {
      add(self.parent_path());  // an installed Python package keeps its modules beside the extension
      add(self.parent_path() / ".." / "lib" / "mocap");
      add(self.parent_path() / ".." / ".." / "lib" / "mocap");  // <build>/python/mocapkit/_mocapkit.so
    }
  }
#ifdef MOCAP_PLUGIN_BUILD_DIR
  add(MOCAP_PLUGIN_BUILD_DIR);
#endif
#ifdef MOCAP_PLUGIN_INSTALL_DIR
  add(MOCAP_PLUGIN_INSTALL_DIR);
#endif
  return folders;
}

const void* TryLoad(const char* name, uint32_t abi, std::string& error) {
  const std::string file = std::string("mocap_") + name + ".so";
  const std::string symbol = std::string("mocap_plugin_") + name;
  std::string tried;
  for (const fs::path& folder : SearchFolders()) {
    const fs::path path = folder / file;
    std::error_code ec;
    if (!fs::exists(path, ec)) {
      tried += "\n  " + path.string() + ": not there";
      continue;
    }
    void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = ::dlerror();
      tried += "\n  " + path.string() + ": " + (why ? why : "cannot load");
      continue;
    }
    // A module that is refused stays loaded, as every module does: unloading the libraries it
    // pulled in would lose what their initializers allocated (LeakSanitizer sees pixman's).
    using Getter = const void* (*)();
    const auto get = reinterpret_cast<Getter>(::dlsym(handle, symbol.c_str()));
    const void* table = get ? get() : nullptr;
    if (!table) {
      tried += "\n  " + path.string() + ": no " + symbol + " in it";
      continue;
    }
    const auto* header = static_cast<const PluginHeader*>(table);
    if (header->abi != abi || !header->version || std::strcmp(header->version, PluginVersion()) != 0) {
      tried += "\n  " + path.string() + ": built for version " + (header->version ? header->version : "?") + " ABI " +
               std::to_string(header->abi) + ", this program is " + PluginVersion() + " ABI " + std::to_string(abi);
      continue;
    }
    return table;  // kept loaded for the life of the process
  }
  error = "cannot load the module " + file + " (MOCAP_PLUGIN_DIR names its folder); tried:" + tried;
  return nullptr;
}

}  // namespace

const char* PluginVersion() { return MOCAP_PLUGIN_VERSION; }

const void* LoadPluginTable(const char* name, uint32_t abi, std::string& error) {
  static std::mutex mutex;
  static std::map<std::string, const void*> loaded;
  const std::lock_guard<std::mutex> lock(mutex);
  if (auto it = loaded.find(name); it != loaded.end()) {
    if (static_cast<const PluginHeader*>(it->second)->abi == abi) return it->second;
    error = std::string("the module mocap_") + name + ".so is loaded with ABI " +
            std::to_string(static_cast<const PluginHeader*>(it->second)->abi) + ", not " + std::to_string(abi);
    return nullptr;
  }
  const void* table = TryLoad(name, abi, error);
  if (table) loaded.emplace(name, table);
  return table;
}

const void* LoadPluginTable(const char* name, uint32_t abi, std::string_view what, const std::string& path,
                            Diagnostics& diagnostics) {
  std::string error;
  const void* table = LoadPluginTable(name, abi, error);
  if (!table) {
    diagnostics.Error(DiagCode::kIo, SourceLocation::File(path), std::string(what) + " is not available: " + error);
  }
  return table;
}

}  // namespace mocap
