// SPDX-License-Identifier: MIT
// Entry points of formats whose readers are not in this build yet. Each reports kUnsupported
// with a location; the format's own source file replaces its pair of functions here.
#include <type_traits>

#include "internal/format_registry.h"

namespace mocap::formats::internal {
namespace {
template <class T>
T Unsupported(const std::string& path, const char* what) {
  T out;
  SourceLocation where;
  where.file = path;
  if constexpr (std::is_same_v<T, Diagnostics>) {
    out.Error(DiagCode::kUnsupported, where, std::string(what) + " is not supported by this build");
  } else {
    out.diagnostics.Error(DiagCode::kUnsupported, where, std::string(what) + " is not supported by this build");
  }
  return out;
}
}  // namespace


}  // namespace mocap::formats::internal
