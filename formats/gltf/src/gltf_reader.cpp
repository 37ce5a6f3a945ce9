// SPDX-License-Identifier: MIT
// glTF reader: structural pre-pass (GLB chunks, JSON depth, URIs), tinygltf decoding with a
// jailed file system and no image loading, then our own semantic validation into GltfAsset.
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <unordered_set>

#include "gltf_internal.h"
#include "mocap/base/sha256.h"
#include "mocap/formats/gltf.h"

namespace mocap::formats {
namespace {

using gltf_internal::AtByte;
using json = nlohmann::json;

constexpr uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;
constexpr uint32_t kChunkBin = 0x004E4942;
constexpr int kMaxJsonDepth = 128;

uint32_t ReadU32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) | (static_cast<uint32_t>(p[2]) << 16) |
         (static_cast<uint32_t>(p[3]) << 24);
}

std::string Ptr(const char* section, size_t index) { return std::string("/") + section + "/" + std::to_string(index); }

// ---------------------------------------------------------------------------------------------
// Pre-pass

struct PrePass {
  std::string json_text;
  uint64_t json_offset = 0;              // byte offset of the JSON in the input
  std::set<std::string> allowed_files;   // decoded (as tinygltf decodes) external buffer names
};

// GLB container checks; fills the JSON range. Returns false on error.
bool CheckGlb(std::span<const uint8_t> bytes, const std::string& file, PrePass& pre, Diagnostics& diag) {
  const uint64_t size = bytes.size();
  if (size < 20) {
    diag.Error(DiagCode::kGltfGlb, AtByte(file, 0), "GLB shorter than its 12-byte header and first chunk header");
    return false;
  }
  const uint32_t version = ReadU32(bytes.data() + 4);
  const uint32_t length = ReadU32(bytes.data() + 8);
  if (version != 2) {
    diag.Error(DiagCode::kGltfGlb, AtByte(file, 4), "GLB version " + std::to_string(version) + " (expected 2)");
    return false;
  }
  if (length != size) {
    diag.Error(DiagCode::kGltfGlb, AtByte(file, 8),
               "GLB header length " + std::to_string(length) + " differs from the file size " + std::to_string(size));
    return false;
  }
  uint64_t offset = 12;
  int chunk_index = 0;
  bool have_bin = false;
  while (offset < size) {
    if (size - offset < 8) {
      diag.Error(DiagCode::kGltfGlb, AtByte(file, offset), "truncated GLB chunk header");
      return false;
    }
    const uint64_t chunk_length = ReadU32(bytes.data() + offset);
    const uint32_t chunk_type = ReadU32(bytes.data() + offset + 4);
    if (chunk_length > size - offset - 8) {
      diag.Error(DiagCode::kGltfGlb, AtByte(file, offset),
                 "GLB chunk " + std::to_string(chunk_index) + " length " + std::to_string(chunk_length) +
                     " exceeds the remaining " + std::to_string(size - offset - 8) + " bytes");
      return false;
    }
    if (chunk_length % 4 != 0) {
      diag.Error(DiagCode::kGltfGlb, AtByte(file, offset),
                 "GLB chunk " + std::to_string(chunk_index) + " length " + std::to_string(chunk_length) +
                     " is not a multiple of 4");
      return false;
    }
    if (chunk_index == 0) {
      if (chunk_type != kChunkJson) {
        diag.Error(DiagCode::kGltfGlb, AtByte(file, offset + 4), "first GLB chunk is not JSON");
        return false;
      }
      if (chunk_length == 0) {
        diag.Error(DiagCode::kGltfGlb, AtByte(file, offset), "empty GLB JSON chunk");
        return false;
      }
      pre.json_offset = offset + 8;
      pre.json_text.assign(reinterpret_cast<const char*>(bytes.data() + offset + 8), static_cast<size_t>(chunk_length));
    } else if (chunk_type == kChunkJson) {
      diag.Error(DiagCode::kGltfGlb, AtByte(file, offset + 4), "second JSON chunk in GLB");
      return false;
    } else if (chunk_type == kChunkBin) {
      if (chunk_index != 1 || have_bin) {
        diag.Error(DiagCode::kGltfGlb, AtByte(file, offset + 4), "BIN chunk is not the second GLB chunk");
        return false;
      }
      have_bin = true;
    }
    offset += 8 + chunk_length;
    ++chunk_index;
  }
  if (chunk_index == 0) {
    diag.Error(DiagCode::kGltfGlb, AtByte(file, 12), "GLB without a JSON chunk");
    return false;
  }
  return true;
}

// Nesting depth of the JSON, without recursion. Returns false (with a diagnostic) when too deep.
bool CheckJsonDepth(const std::string& text, const std::string& file, uint64_t base, Diagnostics& diag) {
  int depth = 0;
  bool in_string = false;
  bool escape = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escape) {
        escape = false;
      } else if (c == '\\') {
        escape = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '{' || c == '[') {
      if (++depth > kMaxJsonDepth) {
        diag.Error(DiagCode::kGltfLimit, AtByte(file, base + i),
                   "JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
        return false;
      }
    } else if (c == '}' || c == ']') {
      --depth;
    }
  }
  return true;
}

bool IsNonNegativeInteger(const json& v, uint64_t limit) {
  if (v.is_number_unsigned()) return v.get<uint64_t>() <= limit;
  if (v.is_number_integer()) return v.get<int64_t>() >= 0 && static_cast<uint64_t>(v.get<int64_t>()) <= limit;
  return false;
}

// asset.version 2.x, asset.minVersion 2.0 if given, and only the required extensions we read.
bool CheckVersionAndExtensions(const json& doc, const std::string& file, Diagnostics& diag) {
  const auto asset = doc.find("asset");
  if (asset == doc.end() || !asset->is_object() || !asset->contains("version") || !(*asset)["version"].is_string()) {
    diag.Error(DiagCode::kGltfJson, SourceLocation::Json(file, "/asset"), "missing asset.version");
    return false;
  }
  const std::string version = (*asset)["version"].get<std::string>();
  if (version.rfind("2.", 0) != 0) {
    diag.Error(DiagCode::kGltfUnsupported, SourceLocation::Json(file, "/asset/version"), "glTF version '" + version + "' (expected 2.x)");
    return false;
  }
  if (asset->contains("minVersion") && (*asset)["minVersion"].is_string() &&
      (*asset)["minVersion"].get<std::string>() != "2.0") {
    diag.Error(DiagCode::kGltfUnsupported, SourceLocation::Json(file, "/asset/minVersion"),
               "asset.minVersion '" + (*asset)["minVersion"].get<std::string>() + "' is not supported");
    return false;
  }
  if (const auto req = doc.find("extensionsRequired"); req != doc.end() && req->is_array()) {
    static const std::set<std::string> kSupported = {"KHR_materials_unlit", "KHR_texture_transform",
                                                     "KHR_mesh_quantization"};
    for (size_t i = 0; i < req->size(); ++i) {
      const json& e = (*req)[i];
      if (!e.is_string() || !kSupported.count(e.get<std::string>())) {
        diag.Error(DiagCode::kGltfUnsupported, SourceLocation::Json(file, Ptr("extensionsRequired", i)),
                   "required extension " + (e.is_string() ? "'" + e.get<std::string>() + "'" : e.dump()) +
                       " is not supported");
        return false;
      }
    }
  }
  return true;
}

// tinygltf drops TRS when a matrix is present: check here. False after an error (all reported).
bool CheckMatrixNodes(const json& doc, const std::string& file, Diagnostics& diag) {
  bool ok = true;
  if (const auto nodes = doc.find("nodes"); nodes != doc.end() && nodes->is_array()) {
    for (size_t i = 0; i < nodes->size(); ++i) {
      const json& n = (*nodes)[i];
      if (n.is_object() && n.contains("matrix") && (n.contains("translation") || n.contains("rotation") || n.contains("scale"))) {
        diag.Error(DiagCode::kGltfNodeGraph, SourceLocation::Json(file, Ptr("nodes", i)), "node has both matrix and translation/rotation/scale");
        ok = false;
      }
    }
  }
  return ok;
}

struct UriCheck {
  const std::string& file;
  bool is_glb = false;
  bool allow_external = false;
  const Limits& limits;
  PrePass& pre;
  Diagnostics& diag;

  // The URIs (and, for buffers, byteLength) of every item of `section`; the allowed external
  // buffers go to pre.allowed_files. False after an error (all reported).
  bool Check(const json& doc, const char* section, bool is_buffer) {
    const auto arr = doc.find(section);
    if (arr == doc.end() || !arr->is_array()) return true;
    bool ok = true;
    for (size_t i = 0; i < arr->size(); ++i) {
      const json& item = (*arr)[i];
      if (!item.is_object()) continue;
      const std::string ptr = Ptr(section, i);
      if (is_buffer && !ByteLengthOk(item, ptr)) ok = false;
      const auto uri = item.find("uri");
      if (uri != item.end() && !UriOk(*uri, ptr, is_buffer)) ok = false;
    }
    return ok;
  }

  bool ByteLengthOk(const json& item, const std::string& ptr) {
    const auto bl = item.find("byteLength");
    if (bl == item.end() || !IsNonNegativeInteger(*bl, limits.max_bytes) ||
        (bl->is_number_unsigned() && bl->get<uint64_t>() == 0)) {
      diag.Error(DiagCode::kGltfLimit, SourceLocation::Json(file, ptr + "/byteLength"),
                 "buffer byteLength must be an integer in 1.." + std::to_string(limits.max_bytes));
      return false;
    }
    return true;
  }

  bool UriOk(const json& uri, const std::string& ptr, bool is_buffer) {
    if (!uri.is_string()) {
      diag.Error(DiagCode::kGltfUri, SourceLocation::Json(file, ptr + "/uri"), "uri is not a string");
      return false;
    }
    const std::string text = uri.get<std::string>();
    if (text.rfind("data:", 0) == 0) {
      if (is_glb && is_buffer) diag.Warning(DiagCode::kGltfUri, SourceLocation::Json(file, ptr + "/uri"), "data: URI inside a GLB");
      return true;
    }
    const std::string problem = gltf_internal::UriProblem(text);
    if (!problem.empty()) {
      diag.Error(DiagCode::kGltfUri, SourceLocation::Json(file, ptr + "/uri"), "refused URI '" + text.substr(0, 200) + "': " + problem);
      return false;
    }
    if (!is_buffer) return true;
    if (!allow_external) {
      diag.Error(DiagCode::kGltfUri, SourceLocation::Json(file, ptr + "/uri"),
                 "external buffer '" + text.substr(0, 200) + "' refused: external files are disabled");
      return false;
    }
    pre.allowed_files.insert(*gltf_internal::PercentDecode(text, true));
    return true;
  }
};

// JSON-level checks that must precede tinygltf: version, required extensions, URIs, sizes.
bool CheckJson(const std::string& file, bool is_glb, bool allow_external, const Limits& limits, PrePass& pre,
               Diagnostics& diag) {
  if (!CheckJsonDepth(pre.json_text, file, pre.json_offset, diag)) return false;
  json doc;
  try {
    doc = json::parse(pre.json_text);
  } catch (const json::parse_error& e) {
    diag.Error(DiagCode::kGltfJson, AtByte(file, pre.json_offset + (e.byte > 0 ? e.byte - 1 : 0)),
               std::string("invalid JSON: ") + e.what());
    return false;
  } catch (const std::exception& e) {
    diag.Error(DiagCode::kGltfJson, AtByte(file, pre.json_offset), std::string("invalid JSON: ") + e.what());
    return false;
  }
  if (!doc.is_object()) {
    diag.Error(DiagCode::kGltfJson, SourceLocation::Json(file, ""), "top-level JSON value is not an object");
    return false;
  }
  if (!CheckVersionAndExtensions(doc, file, diag)) return false;
  bool ok = CheckMatrixNodes(doc, file, diag);
  UriCheck uris{file, is_glb, allow_external, limits, pre, diag};
  ok = uris.Check(doc, "buffers", true) && ok;
  ok = uris.Check(doc, "images", false) && ok;
  return ok;
}

// ---------------------------------------------------------------------------------------------
// Jailed file system for tinygltf

struct FsJail {
  std::string root;            // canonical asset folder ("" = no external files)
  const PrePass* pre = nullptr;
  uint64_t max_bytes = 0;
  std::string refused;         // last refusal, for the diagnostic
};

// Maps tinygltf's joined path back to the allowed relative name; empty if not allowed.
std::string AllowedRelative(const std::string& path, const FsJail& jail) {
  if (jail.root.empty()) return {};
  const std::string prefix = jail.root + "/";
  if (path.size() <= prefix.size() || path.compare(0, prefix.size(), prefix) != 0) return {};
  std::string relative = path.substr(prefix.size());
  if (!jail.pre->allowed_files.count(relative)) return {};
  return relative;
}

bool JailFileExists(const std::string& path, void* user) {
  return !AllowedRelative(path, *static_cast<FsJail*>(user)).empty();
}
std::string JailExpand(const std::string& path, void*) { return path; }  // no shell-style expansion
bool JailRead(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  auto& jail = *static_cast<FsJail*>(user);
  const std::string relative = AllowedRelative(path, jail);
  std::string error;
  if (relative.empty()) {
    error = "not an allowed file";
  } else if (gltf_internal::ReadFileBeneath(jail.root, relative, jail.max_bytes, *out, error)) {
    return true;
  }
  jail.refused = relative + ": " + error;
  if (err) *err = error;
  return false;
}
bool JailWrite(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err = "writing is disabled";
  return false;
}
// Stores nothing: images are never decoded.
bool NoImageLoad(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                 void*) {
  return true;
}

// ---------------------------------------------------------------------------------------------
// Semantic validation and decoding

struct Reader {
  const tinygltf::Model& model;
  const std::string& file;
  const GltfReadOptions& options;
  Diagnostics& diag;
  uint64_t decoded_values = 0;

  void Error(DiagCode code, const std::string& ptr, std::string message) { diag.Error(code, SourceLocation::Json(file, ptr), std::move(message)); }
  void Warning(DiagCode code, const std::string& ptr, std::string message) {
    diag.Warning(code, SourceLocation::Json(file, ptr), std::move(message));
  }

  static int ComponentCount(int type) {
    switch (type) {
      case TINYGLTF_TYPE_SCALAR: return 1;
      case TINYGLTF_TYPE_VEC2: return 2;
      case TINYGLTF_TYPE_VEC3: return 3;
      case TINYGLTF_TYPE_VEC4: return 4;
      case TINYGLTF_TYPE_MAT2: return 4;
      case TINYGLTF_TYPE_MAT3: return 9;
      case TINYGLTF_TYPE_MAT4: return 16;
      default: return 0;
    }
  }
  static int ComponentSize(int component_type) {
    switch (component_type) {
      case TINYGLTF_COMPONENT_TYPE_BYTE:
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
      case TINYGLTF_COMPONENT_TYPE_SHORT:
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
      default: return 0;
    }
  }
  static double ReadComponent(const uint8_t* p, int component_type, bool normalized) {
    switch (component_type) {
      case TINYGLTF_COMPONENT_TYPE_BYTE: {
        const auto v = static_cast<int8_t>(p[0]);
        return normalized ? std::max(v / 127.0, -1.0) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? p[0] / 255.0 : p[0];
      case TINYGLTF_COMPONENT_TYPE_SHORT: {
        int16_t v;
        std::memcpy(&v, p, 2);
        return normalized ? std::max(v / 32767.0, -1.0) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t v;
        std::memcpy(&v, p, 2);
        return normalized ? v / 65535.0 : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        uint32_t v;
        std::memcpy(&v, p, 4);
        return v;
      }
      case TINYGLTF_COMPONENT_TYPE_FLOAT: {
        float v;
        std::memcpy(&v, p, 4);
        return v;
      }
      default: return 0;
    }
  }

  // Byte range [offset, offset + length) of a buffer view, checked against its buffer.
  bool ViewRange(int view_index, const std::string& ptr, const uint8_t*& data, uint64_t& length, int& stride) {
    if (view_index < 0 || static_cast<size_t>(view_index) >= model.bufferViews.size()) {
      Error(DiagCode::kGltfAccessor, ptr, "bufferView " + std::to_string(view_index) + " does not exist");
      return false;
    }
    const auto& view = model.bufferViews[static_cast<size_t>(view_index)];
    const std::string vptr = Ptr("bufferViews", static_cast<size_t>(view_index));
    if (view.buffer < 0 || static_cast<size_t>(view.buffer) >= model.buffers.size()) {
      Error(DiagCode::kGltfAccessor, vptr + "/buffer", "buffer " + std::to_string(view.buffer) + " does not exist");
      return false;
    }
    const auto& buffer = model.buffers[static_cast<size_t>(view.buffer)];
    const uint64_t size = buffer.data.size();
    if (view.byteOffset > size || view.byteLength > size - view.byteOffset) {
      Error(DiagCode::kGltfAccessor, vptr,
            "byteOffset + byteLength (" + std::to_string(view.byteOffset) + " + " + std::to_string(view.byteLength) +
                ") exceeds buffer " + std::to_string(view.buffer) + " (" + std::to_string(size) + " bytes)");
      return false;
    }
    if (view.byteStride != 0 && (view.byteStride < 4 || view.byteStride > 252 || view.byteStride % 4 != 0)) {
      Error(DiagCode::kGltfAccessor, vptr + "/byteStride", "byteStride " + std::to_string(view.byteStride) +
                                                               " must be a multiple of 4 in 4..252");
      return false;
    }
    data = buffer.data.data() + view.byteOffset;
    length = view.byteLength;
    stride = static_cast<int>(view.byteStride);
    return true;
  }

  // Element layout of an accessor: components, component size, and for matrices the column
  // count and padded column size.
  struct Layout {
    int components = 0;
    int csize = 0;
    int columns = 1;
    int rows = 0;
    int column_bytes = 0;
    uint64_t element_size = 0;
  };
  // Components and component size of `acc`; false (with a diagnostic) on a type, component
  // type or normalized flag the spec refuses.
  bool AccessorLayout(const tinygltf::Accessor& acc, const std::string& ptr, Layout& layout) {
    layout.components = ComponentCount(acc.type);
    layout.csize = ComponentSize(acc.componentType);
    if (layout.components == 0) {
      Error(DiagCode::kGltfAccessor, ptr + "/type", "unknown accessor type");
      return false;
    }
    if (layout.csize == 0) {
      Error(DiagCode::kGltfAccessor, ptr + "/componentType",
            "componentType " + std::to_string(acc.componentType) + " is not allowed in glTF 2.0");
      return false;
    }
    if (acc.normalized && (acc.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
                           acc.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)) {
      Error(DiagCode::kGltfAccessor, ptr + "/normalized", "normalized is only allowed on 8- and 16-bit components");
      return false;
    }
    return true;
  }

  // The count of `acc` (at least 1, within the decoded-value limit; else false with a
  // diagnostic), then the rest of `layout`.
  bool CheckCount(const tinygltf::Accessor& acc, const std::string& ptr, Layout& layout) {
    if (acc.count == 0) {
      Error(DiagCode::kGltfAccessor, ptr + "/count", "accessor count must be at least 1");
      return false;
    }
    const uint64_t count = acc.count;
    const auto components = static_cast<uint64_t>(layout.components);
    if (count > options.limits.max_values / components || decoded_values + count * components > options.limits.max_values) {
      diag.Error(DiagCode::kGltfLimit, SourceLocation::Json(file, ptr + "/count"),
                 "accessor count " + std::to_string(count) + " exceeds the decoded-value limit");
      return false;
    }
    // Matrix columns of 1- and 2-byte components are padded to 4 bytes.
    layout.rows = layout.components;
    if (acc.type == TINYGLTF_TYPE_MAT2 || acc.type == TINYGLTF_TYPE_MAT3 || acc.type == TINYGLTF_TYPE_MAT4) {
      layout.columns = acc.type == TINYGLTF_TYPE_MAT2 ? 2 : acc.type == TINYGLTF_TYPE_MAT3 ? 3 : 4;
      layout.rows = layout.columns;
    }
    layout.column_bytes =
        (layout.columns > 1) ? ((layout.rows * layout.csize + 3) / 4) * 4 : layout.rows * layout.csize;
    layout.element_size = static_cast<uint64_t>(layout.column_bytes) * static_cast<uint64_t>(layout.columns);
    return true;
  }

  // The bufferView data of `acc` into `out`, every range checked.
  bool ReadDense(const tinygltf::Accessor& acc, const std::string& ptr, const Layout& layout, std::vector<double>& out) {
    const uint8_t* data = nullptr;
    uint64_t length = 0;
    int stride = 0;
    if (!ViewRange(acc.bufferView, ptr + "/bufferView", data, length, stride)) return false;
    const uint64_t count = acc.count;
    const uint64_t element_size = layout.element_size;
    const uint64_t step = stride ? static_cast<uint64_t>(stride) : element_size;
    if (step < element_size) {
      Error(DiagCode::kGltfAccessor, ptr, "byteStride " + std::to_string(step) + " is smaller than the element (" +
                                              std::to_string(element_size) + " bytes)");
      return false;
    }
    if (acc.byteOffset % static_cast<uint64_t>(layout.csize) != 0) {
      Error(DiagCode::kGltfAccessor, ptr + "/byteOffset", "byteOffset is not a multiple of the component size");
      return false;
    }
    // offset + step * (count - 1) + element_size <= length, without overflow.
    const bool fits = acc.byteOffset <= length && element_size <= length - acc.byteOffset &&
                      (count - 1) <= (length - acc.byteOffset - element_size) / step;
    if (!fits) {
      Error(DiagCode::kGltfAccessor, ptr,
            "byteOffset + count * stride exceeds bufferView " + std::to_string(acc.bufferView) + " (offset " +
                std::to_string(acc.byteOffset) + ", count " + std::to_string(count) + ", stride " +
                std::to_string(step) + ", " + std::to_string(length) + " bytes)");
      return false;
    }
    for (uint64_t i = 0; i < count; ++i) {
      const uint8_t* element = data + acc.byteOffset + i * step;
      double* dst = out.data() + i * static_cast<uint64_t>(layout.components);
      for (int c = 0; c < layout.columns; ++c) {
        for (int r = 0; r < layout.rows; ++r) {
          dst[c * layout.rows + r] =
              ReadComponent(element + c * layout.column_bytes + r * layout.csize, acc.componentType, acc.normalized);
        }
      }
    }
    return true;
  }

  // Decodes accessor `index` into `out` (count * components doubles). `components` gets the
  // component count. Checks every range; false (with a diagnostic) on error.
  bool ReadAccessor(int index, const std::string& user_ptr, std::vector<double>& out, int& components,
                    int* component_type_out = nullptr) {
    if (index < 0 || static_cast<size_t>(index) >= model.accessors.size()) {
      Error(DiagCode::kGltfAccessor, user_ptr, "accessor " + std::to_string(index) + " does not exist");
      return false;
    }
    const auto& acc = model.accessors[static_cast<size_t>(index)];
    const std::string ptr = Ptr("accessors", static_cast<size_t>(index));
    Layout layout;
    const bool layout_ok = AccessorLayout(acc, ptr, layout);
    components = layout.components;
    if (!layout_ok) return false;
    if (component_type_out) *component_type_out = acc.componentType;
    if (!CheckCount(acc, ptr, layout)) return false;
    out.assign(static_cast<size_t>(acc.count * static_cast<uint64_t>(components)), 0.0);
    if (acc.bufferView >= 0 && !ReadDense(acc, ptr, layout, out)) return false;
    if (acc.sparse.isSparse && !ApplySparse(acc, ptr, out, components, layout.csize)) return false;
    if (acc.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT) {
      for (size_t i = 0; i < out.size(); ++i) {
        if (!std::isfinite(out[i])) {
          Error(DiagCode::kGltfAccessor, ptr, "non-finite value at element " + std::to_string(i / static_cast<size_t>(components)));
          return false;
        }
      }
    }
    decoded_values += out.size();
    return true;
  }

  // `n` sparse elements of `element_size` bytes at `byte_offset` in buffer view `view`; `what`
  // is "indices" or "values". False (with a diagnostic) when they do not fit.
  bool SparseRange(int view, int byte_offset, uint64_t n, uint64_t element_size, const std::string& sptr,
                   const char* what, const uint8_t*& data, uint64_t& offset) {
    uint64_t length = 0;
    int stride = 0;
    if (!ViewRange(view, sptr + "/" + what + "/bufferView", data, length, stride)) return false;
    offset = static_cast<uint64_t>(std::max(byte_offset, 0));
    if (byte_offset < 0 || offset > length || n > (length - offset) / element_size) {
      Error(DiagCode::kGltfAccessor, sptr + "/" + what, std::string("sparse ") + what + " exceed their bufferView");
      return false;
    }
    return true;
  }

  bool ApplySparse(const tinygltf::Accessor& acc, const std::string& ptr, std::vector<double>& out, int components,
                   int csize) {
    const std::string sptr = ptr + "/sparse";
    if (acc.sparse.count < 1 || static_cast<uint64_t>(acc.sparse.count) > acc.count) {
      Error(DiagCode::kGltfAccessor, sptr + "/count",
            "sparse count " + std::to_string(acc.sparse.count) + " must be in 1.." + std::to_string(acc.count));
      return false;
    }
    const uint64_t n = static_cast<uint64_t>(acc.sparse.count);
    const int icomp = acc.sparse.indices.componentType;
    const int isize = (icomp == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE)    ? 1
                      : (icomp == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) ? 2
                      : (icomp == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)   ? 4
                                                                          : 0;
    if (isize == 0) {
      Error(DiagCode::kGltfAccessor, sptr + "/indices/componentType", "sparse indices must be unsigned integers");
      return false;
    }
    const uint8_t* idata = nullptr;
    uint64_t ioffset = 0;
    if (!SparseRange(acc.sparse.indices.bufferView, acc.sparse.indices.byteOffset, n, static_cast<uint64_t>(isize), sptr,
                     "indices", idata, ioffset)) {
      return false;
    }
    const uint8_t* vdata = nullptr;
    uint64_t voffset = 0;
    const uint64_t vsize = static_cast<uint64_t>(components) * static_cast<uint64_t>(csize);
    if (!SparseRange(acc.sparse.values.bufferView, acc.sparse.values.byteOffset, n, vsize, sptr, "values", vdata, voffset)) {
      return false;
    }
    int64_t previous = -1;
    for (uint64_t i = 0; i < n; ++i) {
      const double index_value = ReadComponent(idata + ioffset + i * static_cast<uint64_t>(isize), icomp, false);
      const auto index = static_cast<int64_t>(index_value);
      if (index <= previous || static_cast<uint64_t>(index) >= acc.count) {
        Error(DiagCode::kGltfAccessor, sptr + "/indices",
              "sparse index " + std::to_string(index) + " at " + std::to_string(i) +
                  (index <= previous ? " does not increase" : " is out of range"));
        return false;
      }
      previous = index;
      for (int c = 0; c < components; ++c) {
        out[static_cast<size_t>(index) * static_cast<size_t>(components) + static_cast<size_t>(c)] =
            ReadComponent(vdata + voffset + i * vsize + static_cast<uint64_t>(c * csize), acc.componentType, acc.normalized);
      }
    }
    return true;
  }

  // Node TRS / matrix.
  bool ReadNodeTransform(size_t index, GltfNode& node) {
    const auto& n = model.nodes[index];
    const std::string ptr = Ptr("nodes", index);
    auto finite = [](const std::vector<double>& v) {
      return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
    };
    if ((!n.translation.empty() && n.translation.size() != 3) || (!n.rotation.empty() && n.rotation.size() != 4) ||
        (!n.scale.empty() && n.scale.size() != 3) || (!n.matrix.empty() && n.matrix.size() != 16)) {
      Error(DiagCode::kGltfNodeGraph, ptr, "translation/rotation/scale/matrix has the wrong number of values");
      return false;
    }
    if (!finite(n.translation) || !finite(n.rotation) || !finite(n.scale) || !finite(n.matrix)) {
      Error(DiagCode::kGltfNodeGraph, ptr, "non-finite node transform");
      return false;
    }
    if (!n.matrix.empty()) {
      if (!n.translation.empty() || !n.rotation.empty() || !n.scale.empty()) {
        Error(DiagCode::kGltfNodeGraph, ptr, "node has both matrix and translation/rotation/scale");
        return false;
      }
      node.has_matrix = true;
      for (int c = 0; c < 4; ++c) {
        for (int r = 0; r < 4; ++r) node.matrix(r, c) = n.matrix[static_cast<size_t>(c * 4 + r)];
      }
      if (node.matrix(3, 0) != 0 || node.matrix(3, 1) != 0 || node.matrix(3, 2) != 0 || node.matrix(3, 3) != 1) {
        Error(DiagCode::kGltfNodeGraph, ptr + "/matrix", "matrix is not an affine transform (last row must be 0 0 0 1)");
        return false;
      }
      // 1e-5: a rotation written with float32 digits is orthonormal to ~1e-7, shear is not.
      switch (DecomposeTrs(node.matrix, 1e-5, node.rest)) {
        case TrsFit::kExact: break;
        case TrsFit::kZeroScale:
          Warning(DiagCode::kGltfNodeGraph, ptr + "/matrix", "matrix has a zero scale; rotation taken as identity");
          break;
        case TrsFit::kShear:
          Warning(DiagCode::kGltfNodeGraph, ptr + "/matrix",
                  "matrix is not decomposable into TRS (shear); the skeleton keeps the nearest TRS");
          break;
      }
      return true;
    }
    if (!n.translation.empty()) node.rest.translation = Vec3(n.translation[0], n.translation[1], n.translation[2]);
    if (!n.rotation.empty()) {
      Quat q = QuatFromXYZW(n.rotation[0], n.rotation[1], n.rotation[2], n.rotation[3]);
      const double norm = q.norm();
      if (norm < 1e-12) {
        Error(DiagCode::kGltfNodeGraph, ptr + "/rotation", "zero-length rotation quaternion");
        return false;
      }
      if (std::abs(norm - 1.0) > 5e-6) {
        Warning(DiagCode::kGltfNodeGraph, ptr + "/rotation", "rotation is not unit length; normalized");
      }
      node.rest.rotation = Quat(q.coeffs() / norm);
    }
    if (!n.scale.empty()) node.rest.scale = Vec3(n.scale[0], n.scale[1], n.scale[2]);
    node.matrix = node.rest.ToMatrix();
    return true;
  }

  // extras.mocap_units_node {"meters_per_unit": number|null, "up", "forward", "handedness"}; a
  // malformed one is ignored (the node is then an ordinary joint).
  static std::optional<CoordinateSystem> UnitsHint(const tinygltf::Value& extras) {
    if (!extras.IsObject() || !extras.Has("mocap_units_node")) return std::nullopt;
    const tinygltf::Value& u = extras.Get("mocap_units_node");
    if (!u.IsObject() || !u.Get("up").IsString() || !u.Get("forward").IsString() || !u.Get("handedness").IsString()) {
      return std::nullopt;
    }
    const std::optional<Axis> up = ParseAxis(u.Get("up").Get<std::string>());
    const std::optional<Axis> forward = ParseAxis(u.Get("forward").Get<std::string>());
    const std::string hand = u.Get("handedness").Get<std::string>();
    if (!up || !forward || (hand != "right" && hand != "left")) return std::nullopt;
    CoordinateSystem c;
    c.axes = AxisSystem{*up, *forward, hand == "right" ? Handedness::kRight : Handedness::kLeft};
    if (!c.axes.valid()) return std::nullopt;
    c.axes_origin = Origin::kDeclared;
    const tinygltf::Value& m = u.Get("meters_per_unit");
    if (m.IsNumber() && m.GetNumberAsDouble() > 0 && std::isfinite(m.GetNumberAsDouble())) {
      c.meters_per_unit = m.GetNumberAsDouble();
      c.unit_origin = Origin::kDeclared;
    }
    return c;
  }

  // Node i's own fields (no links yet); false after an error.
  bool ReadNode(size_t i, GltfNode& node) {
    const auto& n = model.nodes[i];
    node.name = n.name;
    node.weights = n.weights;
    node.end_site_hint = n.extras.IsObject() && n.extras.Has("mocap_end_site") &&
                         n.extras.Get("mocap_end_site").IsBool() && n.extras.Get("mocap_end_site").Get<bool>();
    node.units_hint = UnitsHint(n.extras);
    bool ok = ReadNodeTransform(i, node);
    if (n.mesh >= 0 && static_cast<size_t>(n.mesh) >= model.meshes.size()) {
      Error(DiagCode::kGltfNodeGraph, Ptr("nodes", i) + "/mesh", "mesh " + std::to_string(n.mesh) + " does not exist");
      ok = false;
    }
    if (n.skin >= 0 && static_cast<size_t>(n.skin) >= model.skins.size()) {
      Error(DiagCode::kGltfSkin, Ptr("nodes", i) + "/skin", "skin " + std::to_string(n.skin) + " does not exist");
      ok = false;
    }
    if (n.skin >= 0 && n.mesh < 0) {
      Error(DiagCode::kGltfSkin, Ptr("nodes", i) + "/skin", "node has a skin but no mesh");
      ok = false;
    }
    node.mesh = n.mesh;
    node.skin = n.skin;
    node.parent = -1;
    return ok;
  }

  // Parents and children from every node's `children`: each node at most one parent.
  bool LinkChildren(GltfAsset& asset) {
    const size_t count = asset.nodes.size();
    for (size_t i = 0; i < count; ++i) {
      const auto& children = model.nodes[i].children;
      for (size_t k = 0; k < children.size(); ++k) {
        const int c = children[k];
        const std::string ptr = Ptr("nodes", i) + "/children/" + std::to_string(k);
        if (c < 0 || static_cast<size_t>(c) >= count) {
          Error(DiagCode::kGltfNodeGraph, ptr, "child node " + std::to_string(c) + " does not exist");
          return false;
        }
        if (static_cast<size_t>(c) == i) {
          Error(DiagCode::kGltfNodeGraph, ptr, "node is its own child");
          return false;
        }
        GltfNode& child = asset.nodes[static_cast<size_t>(c)];
        if (child.parent >= 0) {
          Error(DiagCode::kGltfNodeGraph, ptr,
                "node " + std::to_string(c) + " has two parents (" + std::to_string(child.parent) + " and " +
                    std::to_string(i) + ")");
          return false;
        }
        child.parent = static_cast<int32_t>(i);
        asset.nodes[i].children.push_back(c);
      }
    }
    return true;
  }

  // Parents before children; nodes never reached from a root lie on a cycle.
  bool OrderTopologically(GltfAsset& asset) {
    const size_t count = asset.nodes.size();
    std::vector<int32_t> depth(count, 0);
    asset.topological_order.clear();
    asset.topological_order.reserve(count);
    for (size_t i = 0; i < count; ++i) {
      if (asset.nodes[i].parent < 0) asset.topological_order.push_back(static_cast<int32_t>(i));
    }
    for (size_t head = 0; head < asset.topological_order.size(); ++head) {
      const int32_t n = asset.topological_order[head];
      for (int32_t c : asset.nodes[static_cast<size_t>(n)].children) {
        depth[static_cast<size_t>(c)] = depth[static_cast<size_t>(n)] + 1;
        if (static_cast<uint32_t>(depth[static_cast<size_t>(c)]) >= options.limits.max_depth) {
          diag.Error(DiagCode::kGltfLimit, SourceLocation::Json(file, Ptr("nodes", static_cast<size_t>(c))),
                     "node hierarchy deeper than " + std::to_string(options.limits.max_depth));
          return false;
        }
        asset.topological_order.push_back(c);
      }
    }
    if (asset.topological_order.size() != count) {
      std::vector<uint8_t> seen(count, 0);
      for (int32_t n : asset.topological_order) seen[static_cast<size_t>(n)] = 1;
      size_t first = 0;
      while (seen[first]) ++first;
      Error(DiagCode::kGltfNodeGraph, Ptr("nodes", first), "node graph has a cycle through node " + std::to_string(first));
      return false;
    }
    return true;
  }

  bool ReadNodes(GltfAsset& asset) {
    const size_t count = model.nodes.size();
    if (count > options.limits.max_joints) {
      diag.Error(DiagCode::kGltfLimit, SourceLocation::Json(file, "/nodes"),
                 std::to_string(count) + " nodes exceed the limit of " + std::to_string(options.limits.max_joints));
      return false;
    }
    asset.nodes.resize(count);
    bool ok = true;
    for (size_t i = 0; i < count; ++i) ok = ReadNode(i, asset.nodes[i]) && ok;
    return ok && LinkChildren(asset) && OrderTopologically(asset);
  }

  bool ReadScenes(GltfAsset& asset) {
    const size_t count = asset.nodes.size();
    for (size_t s = 0; s < model.scenes.size(); ++s) {
      std::vector<int32_t> roots;
      std::set<int32_t> unique;
      for (size_t k = 0; k < model.scenes[s].nodes.size(); ++k) {
        const int n = model.scenes[s].nodes[k];
        const std::string ptr = Ptr("scenes", s) + "/nodes/" + std::to_string(k);
        if (n < 0 || static_cast<size_t>(n) >= count) {
          Error(DiagCode::kGltfNodeGraph, ptr, "scene node " + std::to_string(n) + " does not exist");
          return false;
        }
        if (asset.nodes[static_cast<size_t>(n)].parent >= 0) {
          Error(DiagCode::kGltfNodeGraph, ptr, "scene root node " + std::to_string(n) + " is another node's child");
          return false;
        }
        if (!unique.insert(n).second) {
          Error(DiagCode::kGltfNodeGraph, ptr, "node " + std::to_string(n) + " listed twice in the scene");
          return false;
        }
        roots.push_back(n);
      }
      asset.scenes.push_back(std::move(roots));
    }
    asset.default_scene = model.defaultScene;
    if (asset.default_scene >= 0 && static_cast<size_t>(asset.default_scene) >= asset.scenes.size()) {
      Error(DiagCode::kGltfNodeGraph, "/scene", "default scene " + std::to_string(asset.default_scene) + " does not exist");
      return false;
    }
    const int32_t shown = asset.default_scene >= 0 ? asset.default_scene : (asset.scenes.empty() ? -1 : 0);
    if (shown >= 0) {
      for (int32_t n : asset.topological_order) {
        GltfNode& node = asset.nodes[static_cast<size_t>(n)];
        if (node.parent < 0) {
          const auto& roots = asset.scenes[static_cast<size_t>(shown)];
          node.in_default_scene = std::find(roots.begin(), roots.end(), n) != roots.end();
        } else {
          node.in_default_scene = asset.nodes[static_cast<size_t>(node.parent)].in_default_scene;
        }
      }
    }
    return true;
  }

  // Root node of n.
  static int32_t RootOf(const GltfAsset& asset, int32_t n) {
    while (asset.nodes[static_cast<size_t>(n)].parent >= 0) n = asset.nodes[static_cast<size_t>(n)].parent;
    return n;
  }

  // Skin k's joints (distinct, existing nodes), `skeleton` and inverse bind matrices.
  bool ReadSkin(size_t k, size_t node_count, GltfSkin& skin) {
    const auto& s = model.skins[k];
    const std::string ptr = Ptr("skins", k);
    skin.name = s.name;
    if (s.joints.empty()) {
      Error(DiagCode::kGltfSkin, ptr + "/joints", "skin has no joints");
      return false;
    }
    if (s.joints.size() > 65536) {
      diag.Error(DiagCode::kGltfLimit, SourceLocation::Json(file, ptr + "/joints"), "skin has more than 65536 joints");
      return false;
    }
    std::set<int> unique;
    for (size_t j = 0; j < s.joints.size(); ++j) {
      const int n = s.joints[j];
      const std::string jptr = ptr + "/joints/" + std::to_string(j);
      if (n < 0 || static_cast<size_t>(n) >= node_count) {
        Error(DiagCode::kGltfSkin, jptr, "joint node " + std::to_string(n) + " does not exist");
        return false;
      }
      if (!unique.insert(n).second) {
        Error(DiagCode::kGltfSkin, jptr, "joint node " + std::to_string(n) + " listed twice");
        return false;
      }
      skin.joints.push_back(n);
    }
    if (s.skeleton >= 0 && static_cast<size_t>(s.skeleton) >= node_count) {
      Error(DiagCode::kGltfSkin, ptr + "/skeleton", "skeleton node " + std::to_string(s.skeleton) + " does not exist");
      return false;
    }
    skin.skeleton = s.skeleton;
    skin.inverse_bind.assign(skin.joints.size(), Mat4::Identity());
    return s.inverseBindMatrices < 0 || ReadInverseBind(s.inverseBindMatrices, ptr, skin);
  }

  bool ReadInverseBind(int accessor, const std::string& ptr, GltfSkin& skin) {
    std::vector<double> values;
    int components = 0;
    if (!ReadAccessor(accessor, ptr + "/inverseBindMatrices", values, components)) return false;
    const auto& acc = model.accessors[static_cast<size_t>(accessor)];
    if (acc.type != TINYGLTF_TYPE_MAT4 || acc.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT) {
      Error(DiagCode::kGltfSkin, ptr + "/inverseBindMatrices", "inverseBindMatrices must be MAT4 float");
      return false;
    }
    if (acc.count < skin.joints.size()) {
      Error(DiagCode::kGltfSkin, ptr + "/inverseBindMatrices",
            "inverseBindMatrices has " + std::to_string(acc.count) + " matrices for " +
                std::to_string(skin.joints.size()) + " joints");
      return false;
    }
    for (size_t j = 0; j < skin.joints.size(); ++j) {
      for (int c = 0; c < 4; ++c) {
        for (int r = 0; r < 4; ++r) skin.inverse_bind[j](r, c) = values[j * 16 + static_cast<size_t>(c * 4 + r)];
      }
    }
    return true;
  }

  // The spec: a skin's joints MUST have a common root (one node tree): an error. `skeleton`,
  // when given, MUST be that root or one of its ancestors: a warning, as nothing here uses it.
  bool CheckSkinTree(const GltfAsset& asset, size_t k) {
    const GltfSkin& skin = asset.skins[k];
    const std::string ptr = Ptr("skins", k);
    const int32_t root = RootOf(asset, skin.joints[0]);
    for (size_t j = 1; j < skin.joints.size(); ++j) {
      if (RootOf(asset, skin.joints[j]) != root) {
        Error(DiagCode::kGltfSkin, ptr + "/joints/" + std::to_string(j),
              "skin joint node " + std::to_string(skin.joints[j]) + " is outside the node tree of joint node " +
                  std::to_string(skin.joints[0]) + " (a skin's joints must have a common root)");
        return false;
      }
    }
    if (skin.skeleton < 0) return true;
    for (size_t j = 0; j < skin.joints.size(); ++j) {
      int32_t n = skin.joints[j];
      while (n >= 0 && n != skin.skeleton) n = asset.nodes[static_cast<size_t>(n)].parent;
      if (n < 0) {  // `skeleton` is only a hint here (posing uses the joints' own nodes)
        Warning(DiagCode::kGltfSkin, ptr + "/skeleton",
                "skeleton node " + std::to_string(skin.skeleton) + " is not an ancestor of joint node " +
                    std::to_string(skin.joints[j]) + " (skins/" + std::to_string(k) + "/joints/" + std::to_string(j) +
                    "); ignored");
        break;
      }
    }
    return true;
  }

  // Joints must live in the scenes of the nodes that use the skin (or in no scene at all, as
  // glTF-Asset-Generator's Animation_Skin_03 does: a joint tree of its own, valid glTF that
  // three.js and the validator accept; then a warning).
  bool CheckSkinScenes(const GltfAsset& asset) {
    // Scenes that contain each root.
    std::map<int32_t, std::set<size_t>> scenes_of_root;
    for (size_t s = 0; s < asset.scenes.size(); ++s) {
      for (int32_t r : asset.scenes[s]) scenes_of_root[r].insert(s);
    }
    for (size_t i = 0; i < asset.nodes.size(); ++i) {
      const int32_t sk = asset.nodes[i].skin;
      if (sk < 0) continue;
      const auto& node_scenes = scenes_of_root[RootOf(asset, static_cast<int32_t>(i))];
      const GltfSkin& skin = asset.skins[static_cast<size_t>(sk)];
      for (size_t j = 0; j < skin.joints.size(); ++j) {
        const auto it = scenes_of_root.find(RootOf(asset, skin.joints[j]));
        const std::string jptr = Ptr("skins", static_cast<size_t>(sk)) + "/joints/" + std::to_string(j);
        if (it == scenes_of_root.end() || it->second.empty()) {
          if (!node_scenes.empty()) {
            Warning(DiagCode::kGltfSkin, jptr, "skin joint node " + std::to_string(skin.joints[j]) + " is in no scene");
          }
          continue;
        }
        bool shared = false;
        for (size_t s : it->second) shared = shared || node_scenes.count(s);
        if (!node_scenes.empty() && !shared) {
          Error(DiagCode::kGltfSkin, jptr,
                "skin joint node " + std::to_string(skin.joints[j]) + " is outside the scene of skinned node " +
                    std::to_string(i));
          return false;
        }
      }
    }
    return true;
  }

  bool ReadSkins(GltfAsset& asset) {
    for (size_t k = 0; k < model.skins.size(); ++k) {
      GltfSkin skin;
      if (!ReadSkin(k, asset.nodes.size(), skin)) return false;
      asset.skins.push_back(std::move(skin));
    }
    for (size_t k = 0; k < asset.skins.size(); ++k) {
      if (!CheckSkinTree(asset, k)) return false;
    }
    return CheckSkinScenes(asset);
  }

  // Attribute `semantic` of the primitive at `ptr`: accessor `accessor` with `want_components`.
  bool ReadAttribute(const std::string& ptr, const std::string& semantic, int accessor, int want_components,
                     std::vector<double>& v, int* ctype = nullptr) {
    int components = 0;
    if (!ReadAccessor(accessor, ptr + "/attributes/" + semantic, v, components, ctype)) return false;
    if (components != want_components) {
      Error(DiagCode::kGltfMesh, ptr + "/attributes/" + semantic,
            semantic + " has " + std::to_string(components) + " components (expected " + std::to_string(want_components) +
                ")");
      return false;
    }
    return true;
  }

  // An attribute with `comps` components per POSITION vertex.
  bool SameCount(const std::string& ptr, const std::string& semantic, const std::vector<double>& v, int comps,
                 size_t vertex_count) {
    if (v.size() != vertex_count * static_cast<size_t>(comps)) {
      Error(DiagCode::kGltfMesh, ptr + "/attributes/" + semantic,
            semantic + " count differs from POSITION count " + std::to_string(vertex_count));
      return false;
    }
    return true;
  }

  // NORMAL and TEXCOORD_0, when present.
  bool ReadNormalsAndUvs(const tinygltf::Primitive& prim, const std::string& ptr, GltfPrimitive& out) {
    const size_t vertex_count = out.geometry.vertex_count();
    std::vector<double> values;
    if (auto it = prim.attributes.find("NORMAL"); it != prim.attributes.end()) {
      if (!ReadAttribute(ptr, "NORMAL", it->second, 3, values) || !SameCount(ptr, "NORMAL", values, 3, vertex_count)) {
        return false;
      }
      out.geometry.normals.assign(values.begin(), values.end());
    }
    if (auto it = prim.attributes.find("TEXCOORD_0"); it != prim.attributes.end()) {
      if (!ReadAttribute(ptr, "TEXCOORD_0", it->second, 2, values) ||
          !SameCount(ptr, "TEXCOORD_0", values, 2, vertex_count)) {
        return false;
      }
      out.geometry.uvs.assign(values.begin(), values.end());
    }
    return true;
  }

  // Every JOINTS_n/WEIGHTS_n pair merged per vertex (zero weights dropped, largest first).
  bool ReadInfluences(const tinygltf::Primitive& prim, const std::string& ptr, GltfPrimitive& out) {
    const size_t vertex_count = out.geometry.vertex_count();
    std::vector<std::vector<std::pair<uint16_t, float>>> per_vertex(vertex_count);
    for (int set = 0;; ++set) {
      const std::string js = "JOINTS_" + std::to_string(set);
      const std::string ws = "WEIGHTS_" + std::to_string(set);
      const auto jt = prim.attributes.find(js);
      const auto wt = prim.attributes.find(ws);
      if (jt == prim.attributes.end() && wt == prim.attributes.end()) break;
      if (jt == prim.attributes.end() || wt == prim.attributes.end()) {
        Error(DiagCode::kGltfMesh, ptr + "/attributes", js + " and " + ws + " must come in pairs");
        return false;
      }
      std::vector<double> joints;
      std::vector<double> weights;
      int jtype = 0;
      int wtype = 0;
      if (!ReadAttribute(ptr, js, jt->second, 4, joints, &jtype) || !SameCount(ptr, js, joints, 4, vertex_count)) return false;
      if (!ReadAttribute(ptr, ws, wt->second, 4, weights, &wtype) || !SameCount(ptr, ws, weights, 4, vertex_count)) return false;
      if (jtype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && jtype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
        Error(DiagCode::kGltfMesh, ptr + "/attributes/" + js, js + " must be unsigned byte or short");
        return false;
      }
      const auto& wacc = model.accessors[static_cast<size_t>(wt->second)];
      if (wtype != TINYGLTF_COMPONENT_TYPE_FLOAT && !wacc.normalized) {
        Error(DiagCode::kGltfMesh, ptr + "/attributes/" + ws, ws + " must be float or normalized integers");
        return false;
      }
      for (size_t v = 0; v < vertex_count; ++v) {
        for (int c = 0; c < 4; ++c) {
          const double w = weights[v * 4 + static_cast<size_t>(c)];
          if (w < 0) {
            Error(DiagCode::kGltfMesh, ptr + "/attributes/" + ws, "negative weight at vertex " + std::to_string(v));
            return false;
          }
          if (w > 0) {
            per_vertex[v].emplace_back(static_cast<uint16_t>(joints[v * 4 + static_cast<size_t>(c)]), static_cast<float>(w));
          }
        }
      }
      out.influence_sets = set + 1;
    }
    if (out.influence_sets == 0) return true;
    out.influences = skin::InfluencesFromLists(per_vertex);
    return true;
  }

  // Triangles: the indices as written, or every vertex in order when there are none.
  bool ReadTriangles(const tinygltf::Primitive& prim, const std::string& ptr, GltfPrimitive& out) {
    const size_t vertex_count = out.geometry.vertex_count();
    if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) {
      Warning(DiagCode::kGltfMesh, ptr + "/mode", "non-triangle primitive: no triangles kept");
      return true;
    }
    if (prim.indices < 0) {
      if (vertex_count % 3 == 0) {
        for (size_t i = 0; i < vertex_count; ++i) out.geometry.triangles.push_back(static_cast<uint32_t>(i));
      }
      return true;
    }
    std::vector<double> values;
    int components = 0;
    int ctype = 0;
    if (!ReadAccessor(prim.indices, ptr + "/indices", values, components, &ctype)) return false;
    if (components != 1 || ctype == TINYGLTF_COMPONENT_TYPE_FLOAT || ctype == TINYGLTF_COMPONENT_TYPE_BYTE ||
        ctype == TINYGLTF_COMPONENT_TYPE_SHORT) {
      Error(DiagCode::kGltfMesh, ptr + "/indices", "indices must be unsigned integer scalars");
      return false;
    }
    if (values.size() % 3 != 0) {
      Error(DiagCode::kGltfMesh, ptr + "/indices", "triangle index count is not a multiple of 3");
      return false;
    }
    for (size_t i = 0; i < values.size(); ++i) {
      if (values[i] >= static_cast<double>(vertex_count)) {
        Error(DiagCode::kGltfMesh, ptr + "/indices",
              "index " + std::to_string(static_cast<uint64_t>(values[i])) + " at " + std::to_string(i) +
                  " exceeds the vertex count " + std::to_string(vertex_count));
        return false;
      }
      out.geometry.triangles.push_back(static_cast<uint32_t>(values[i]));
    }
    return true;
  }

  // Morph targets (POSITION deltas) and the mesh's default weights.
  bool ReadMorphTargets(const tinygltf::Mesh& mesh, size_t m, const tinygltf::Primitive& prim, const std::string& ptr,
                        GltfPrimitive& out) {
    const size_t vertex_count = out.geometry.vertex_count();
    std::vector<double> values;
    int components = 0;
    for (size_t t = 0; t < prim.targets.size(); ++t) {
      std::vector<float> deltas(vertex_count * 3, 0.0f);
      if (auto it = prim.targets[t].find("POSITION"); it != prim.targets[t].end()) {
        const std::string tptr = ptr + "/targets/" + std::to_string(t) + "/POSITION";
        if (!ReadAccessor(it->second, tptr, values, components)) return false;
        if (components != 3 || values.size() != vertex_count * 3) {
          Error(DiagCode::kGltfMesh, tptr, "morph target POSITION must be VEC3 with the vertex count");
          return false;
        }
        deltas.assign(values.begin(), values.end());
      }
      out.geometry.morph_position_deltas.push_back(std::move(deltas));
    }
    out.geometry.morph_default_weights.assign(prim.targets.size(), 0.0f);
    if (mesh.weights.empty()) return true;
    if (mesh.weights.size() != prim.targets.size()) {
      Error(DiagCode::kGltfMesh, Ptr("meshes", m) + "/weights", "mesh weights count differs from morph target count");
      return false;
    }
    for (size_t t = 0; t < mesh.weights.size(); ++t) out.geometry.morph_default_weights[t] = static_cast<float>(mesh.weights[t]);
    return true;
  }

  // Primitive p of mesh m (one without POSITION is kept empty, with a warning).
  bool ReadPrimitive(size_t m, size_t p, GltfPrimitive& out) {
    const auto& mesh = model.meshes[m];
    const auto& prim = mesh.primitives[p];
    const std::string ptr = Ptr("meshes", m) + "/primitives/" + std::to_string(p);
    out.mesh = static_cast<int32_t>(m);
    out.primitive = static_cast<int32_t>(p);
    out.mesh_name = mesh.name;
    out.geometry.name = mesh.name;
    const auto pos = prim.attributes.find("POSITION");
    if (pos == prim.attributes.end()) {
      Warning(DiagCode::kGltfMesh, ptr + "/attributes", "primitive has no POSITION; skipped");
      return true;
    }
    std::vector<double> values;
    if (!ReadAttribute(ptr, "POSITION", pos->second, 3, values)) return false;
    out.geometry.positions.assign(values.begin(), values.end());
    return ReadNormalsAndUvs(prim, ptr, out) && ReadInfluences(prim, ptr, out) && ReadTriangles(prim, ptr, out) &&
           ReadMorphTargets(mesh, m, prim, ptr, out);
  }

  // Joint indices of every skinned instance must lie in its skin.
  bool CheckInfluenceJoints(const GltfAsset& asset) {
    for (size_t i = 0; i < asset.nodes.size(); ++i) {
      const GltfNode& node = asset.nodes[i];
      if (node.mesh < 0) continue;
      size_t joint_count = node.skin >= 0 ? asset.skins[static_cast<size_t>(node.skin)].joints.size() : 0;
      for (const auto& prim : asset.primitives) {
        if (prim.mesh != node.mesh || prim.influence_sets == 0) continue;
        if (node.skin < 0) {
          Warning(DiagCode::kGltfSkin, Ptr("nodes", i), "skinned mesh on a node without a skin");
          continue;
        }
        for (uint16_t j : prim.influences.joints) {
          if (j >= joint_count) {
            Error(DiagCode::kGltfSkin,
                  Ptr("meshes", static_cast<size_t>(prim.mesh)) + "/primitives/" + std::to_string(prim.primitive),
                  "joint index " + std::to_string(j) + " exceeds the " + std::to_string(joint_count) +
                      " joints of skin " + std::to_string(node.skin));
            return false;
          }
        }
      }
    }
    return true;
  }

  bool ReadMeshes(GltfAsset& asset) {
    for (size_t m = 0; m < model.meshes.size(); ++m) {
      for (size_t p = 0; p < model.meshes[m].primitives.size(); ++p) {
        GltfPrimitive out;
        if (!ReadPrimitive(m, p, out)) return false;
        asset.primitives.push_back(std::move(out));
      }
    }
    return CheckInfluenceJoints(asset);
  }

  // The target path of channel `cptr` and its component count (weights: 1 per accessor element).
  bool ReadTargetPath(const std::string& path, const std::string& cptr, GltfTrack& track, int& want) {
    if (path == "translation") {
      track.path = GltfPath::kTranslation;
      want = 3;
    } else if (path == "rotation") {
      track.path = GltfPath::kRotation;
      want = 4;
    } else if (path == "scale") {
      track.path = GltfPath::kScale;
      want = 3;
    } else if (path == "weights") {
      track.path = GltfPath::kWeights;
      want = 1;
    } else {
      Error(DiagCode::kGltfAnimation, cptr + "/target/path", "unknown target path '" + path + "'");
      return false;
    }
    return true;
  }

  bool ReadInterpolation(const std::string& interpolation, const std::string& sptr, GltfTrack& track) {
    if (interpolation == "STEP") {
      track.interpolation = GltfInterpolation::kStep;
    } else if (interpolation == "CUBICSPLINE") {
      track.interpolation = GltfInterpolation::kCubicSpline;
    } else if (interpolation == "LINEAR" || interpolation.empty()) {
      track.interpolation = GltfInterpolation::kLinear;
    } else {
      Error(DiagCode::kGltfAnimation, sptr + "/interpolation", "unknown interpolation '" + interpolation + "'");
      return false;
    }
    return true;
  }

  // Sampler input: float scalars, non-negative, non-decreasing (a repeated time is a warning).
  bool ReadKeyTimes(int accessor, const std::string& sptr, GltfTrack& track) {
    int components = 0;
    int ctype = 0;
    if (!ReadAccessor(accessor, sptr + "/input", track.times, components, &ctype)) return false;
    if (components != 1 || ctype != TINYGLTF_COMPONENT_TYPE_FLOAT) {
      Error(DiagCode::kGltfAnimation, sptr + "/input", "animation input must be float scalars");
      return false;
    }
    for (size_t k = 0; k < track.times.size(); ++k) {
      if (track.times[k] < 0) {
        Error(DiagCode::kGltfAnimation, sptr + "/input", "negative key time at key " + std::to_string(k));
        return false;
      }
      if (k > 0 && track.times[k] < track.times[k - 1]) {
        Error(DiagCode::kGltfAnimation, sptr + "/input",
              "key times decrease at key " + std::to_string(k) + " (" + std::to_string(track.times[k - 1]) + " > " +
                  std::to_string(track.times[k]) + ")");
        return false;
      }
      if (k > 0 && track.times[k] == track.times[k - 1]) {
        Warning(DiagCode::kGltfAnimation, sptr + "/input", "repeated key time");
      }
    }
    return true;
  }

  // Sampler output: one value (CUBICSPLINE: three) of `want` components per key time.
  bool ReadKeyValues(int accessor, const std::string& sptr, int want, GltfTrack& track) {
    int components = 0;
    if (!ReadAccessor(accessor, sptr + "/output", track.values, components)) return false;
    const size_t keys = track.times.size();
    const size_t per_key = track.interpolation == GltfInterpolation::kCubicSpline ? 3 : 1;
    if (track.interpolation == GltfInterpolation::kCubicSpline && keys < 2) {
      Error(DiagCode::kGltfAnimation, sptr, "CUBICSPLINE needs at least 2 keys");
      return false;
    }
    if (track.path == GltfPath::kWeights) {
      if (components != 1 || track.values.size() % (keys * per_key) != 0) {
        Error(DiagCode::kGltfAnimation, sptr + "/output", "weights output count is not a multiple of the key count");
        return false;
      }
      track.components = static_cast<int32_t>(track.values.size() / (keys * per_key));
      return true;
    }
    if (components != want) {
      Error(DiagCode::kGltfAnimation, sptr + "/output",
            "output has " + std::to_string(components) + " components (expected " + std::to_string(want) + ")");
      return false;
    }
    if (track.values.size() != keys * per_key * static_cast<size_t>(want)) {
      Error(DiagCode::kGltfAnimation, sptr + "/output",
            "output count " + std::to_string(track.values.size() / static_cast<size_t>(want)) +
                " differs from input count " + std::to_string(keys) + (per_key == 3 ? " x 3 (CUBICSPLINE)" : ""));
      return false;
    }
    track.components = want;
    return true;
  }

  // Channel c of animation a as a track; `skip` when it targets no node (an extension's target).
  // `targets` collects (node, path) pairs to warn about a second channel for one of them.
  bool ReadTrack(const GltfAsset& asset, size_t a, size_t c, std::set<std::pair<int, std::string>>& targets,
                 GltfTrack& track, bool& skip) {
    const auto& anim = model.animations[a];
    const auto& ch = anim.channels[c];
    const std::string aptr = Ptr("animations", a);
    const std::string cptr = aptr + "/channels/" + std::to_string(c);
    skip = false;
    if (ch.sampler < 0 || static_cast<size_t>(ch.sampler) >= anim.samplers.size()) {
      Error(DiagCode::kGltfAnimation, cptr + "/sampler", "sampler " + std::to_string(ch.sampler) + " does not exist");
      return false;
    }
    if (ch.target_node < 0) {  // targets something else (extension): ignored
      skip = true;
      return true;
    }
    if (static_cast<size_t>(ch.target_node) >= asset.nodes.size()) {
      Error(DiagCode::kGltfAnimation, cptr + "/target/node", "target node " + std::to_string(ch.target_node) + " does not exist");
      return false;
    }
    track.node = ch.target_node;
    int want = 0;
    if (!ReadTargetPath(ch.target_path, cptr, track, want)) return false;
    if (asset.nodes[static_cast<size_t>(ch.target_node)].has_matrix) {
      Error(DiagCode::kGltfAnimation, cptr + "/target/node", "animation targets a node with a matrix");
      return false;
    }
    if (!targets.insert({ch.target_node, ch.target_path}).second) {
      Warning(DiagCode::kGltfAnimation, cptr, "second channel for the same node and path; the last one wins");
    }
    const auto& sampler = anim.samplers[static_cast<size_t>(ch.sampler)];
    const std::string sptr = aptr + "/samplers/" + std::to_string(ch.sampler);
    return ReadInterpolation(sampler.interpolation, sptr, track) && ReadKeyTimes(sampler.input, sptr, track) &&
           ReadKeyValues(sampler.output, sptr, want, track);
  }

  bool ReadAnimations(GltfAsset& asset) {
    for (size_t a = 0; a < model.animations.size(); ++a) {
      GltfAnimation out;
      out.name = model.animations[a].name;
      bool any = false;
      std::set<std::pair<int, std::string>> targets;
      for (size_t c = 0; c < model.animations[a].channels.size(); ++c) {
        GltfTrack track;
        bool skip = false;
        if (!ReadTrack(asset, a, c, targets, track, skip)) return false;
        if (skip) continue;
        if (!any) {
          out.first_key_s = track.times.front();
          out.duration_s = track.times.back();
          any = true;
        } else {
          out.first_key_s = std::min(out.first_key_s, track.times.front());
          out.duration_s = std::max(out.duration_s, track.times.back());
        }
        out.tracks.push_back(std::move(track));
      }
      asset.animations.push_back(std::move(out));
    }
    return true;
  }
};

// tinygltf's decoding of the checked input, external buffers read through the jail (inside
// `base_dir` only, and only those the pre-pass allowed). False (with a diagnostic) on error.
bool Decode(std::span<const uint8_t> bytes, const std::string& file, const std::string& base_dir,
            const GltfReadOptions& options, bool is_glb, const PrePass& pre, tinygltf::Model& model, Diagnostics& diag) {
  FsJail jail;
  jail.pre = &pre;
  jail.max_bytes = options.limits.max_bytes;
  if (!base_dir.empty() && options.allow_external_files) {
    std::error_code ec;
    const auto canonical = std::filesystem::canonical(base_dir.empty() ? "." : base_dir, ec);
    if (!ec) jail.root = canonical.string();
  }
  tinygltf::TinyGLTF loader;
  tinygltf::FsCallbacks fs{};
  fs.FileExists = &JailFileExists;
  fs.ExpandFilePath = &JailExpand;
  fs.ReadWholeFile = &JailRead;
  fs.WriteWholeFile = &JailWrite;
  fs.user_data = &jail;
  loader.SetFsCallbacks(fs);
  loader.SetImageLoader(&NoImageLoad, nullptr);
  std::string err;
  std::string warn;
  bool ok = false;
  try {
    if (is_glb) {
      ok = loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), static_cast<unsigned int>(bytes.size()),
                                       jail.root);
    } else {
      ok = loader.LoadASCIIFromString(&model, &err, &warn, pre.json_text.data(),
                                      static_cast<unsigned int>(pre.json_text.size()), jail.root);
    }
  } catch (const std::exception& e) {
    err = std::string("decoder exception: ") + e.what();
    ok = false;
  } catch (...) {
    err = "decoder exception";
    ok = false;
  }
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == '\r')) err.pop_back();
    std::replace(err.begin(), err.end(), '\n', ';');
    if (!jail.refused.empty()) err += " (" + jail.refused + ")";
    diag.Error(DiagCode::kGltfJson, AtByte(file, pre.json_offset), "glTF decoding failed: " + err);
  }
  return ok;
}

}  // namespace

ParseResult<GltfAsset> ParseGltf(std::span<const uint8_t> bytes, std::string_view file_name,
                                 const std::string& base_dir, const GltfReadOptions& options) {
  ParseResult<GltfAsset> result;
  Diagnostics& diag = result.diagnostics;
  const std::string file(file_name);
  if (bytes.size() > options.limits.max_bytes || bytes.size() > std::numeric_limits<uint32_t>::max()) {
    diag.Error(DiagCode::kLimitExceeded, AtByte(file, 0), "input larger than the configured limit");
    return result;
  }
  const bool is_glb = bytes.size() >= 4 && ReadU32(bytes.data()) == kGlbMagic;
  PrePass pre;
  if (is_glb) {
    if (!CheckGlb(bytes, file, pre, diag)) return result;
  } else {
    pre.json_text.assign(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    if (pre.json_text.find('\0') != std::string::npos) {
      diag.Error(DiagCode::kGltfJson, AtByte(file, pre.json_text.find('\0')), "NUL byte in glTF JSON");
      return result;
    }
  }
  if (!CheckJson(file, is_glb, options.allow_external_files && !base_dir.empty(), options.limits, pre, diag)) return result;

  tinygltf::Model model;
  if (!Decode(bytes, file, base_dir, options, is_glb, pre, model, diag)) return result;

  GltfAsset asset;
  asset.file = file;
  asset.generator = model.asset.generator;
  asset.copyright = model.asset.copyright;
  Reader reader{model, file, options, diag};
  if (!reader.ReadNodes(asset) || !reader.ReadScenes(asset) || !reader.ReadSkins(asset) || !reader.ReadMeshes(asset) ||
      !reader.ReadAnimations(asset)) {
    return result;
  }
  if (options.strict) diag.PromoteWarnings();
  if (!diag.HasErrors()) result.value = std::move(asset);
  return result;
}

ParseResult<GltfAsset> ReadGltfFile(const std::string& path, const GltfReadOptions& options, std::string* sha256) {
  ParseResult<GltfAsset> result;
  const auto bytes = ReadFileBytes(path, options.limits.max_bytes, result.diagnostics);
  if (!bytes) return result;
  if (sha256) *sha256 = Sha256Hex(*bytes);
  std::string dir = std::filesystem::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  auto parsed = ParseGltf(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size()),
                          path, dir, options);
  return parsed;
}

std::optional<int32_t> FindGltfAnimation(const GltfAsset& asset, std::string_view text) {
  if (text.empty()) return asset.animations.empty() ? std::optional<int32_t>(-1) : std::optional<int32_t>(0);
  for (size_t i = 0; i < asset.animations.size(); ++i) {
    if (asset.animations[i].name == text) return static_cast<int32_t>(i);
  }
  int64_t value = 0;
  if (text.size() > 9) return std::nullopt;
  for (char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
    value = value * 10 + (c - '0');
  }
  if (value < static_cast<int64_t>(asset.animations.size())) return static_cast<int32_t>(value);
  return std::nullopt;
}

}  // namespace mocap::formats
