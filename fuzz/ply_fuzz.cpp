// SPDX-License-Identifier: MIT
// PLY meshes and point clouds: the input is the file (any encoding, as its header says). A mesh
// that is read must validate (indices in range, values finite).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "mocap/formats/ply.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap::formats;
  PlyReadOptions options;  // counts are bounded by the input's size, so no smaller limits are needed
  options.max_face_corners = 1024;
  const auto r = ParsePly(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.ply", options);
  if (r.ok() && !r.value->mesh.Validate().empty()) std::abort();
  return 0;
}
