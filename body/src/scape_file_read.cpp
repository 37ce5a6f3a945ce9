// SPDX-License-Identifier: MIT
// Reading .scape files (layout and the refusals in scape_file.h).
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "mocap/base/file_io.h"
#include "mocap/base/json_document.h"
#include "mocap/body/scape_file.h"
#include "scape_file_layout.h"

namespace mocap::body {
namespace {

using internal::kScapeArrayCount;
using internal::kScapeArrays;

struct ArrayPlace {
  uint64_t offset = 0, length = 0;
};

// One parse: the bytes, where errors are located, and the typed accessors of the JSON header,
// each reporting a missing or mistyped member at its JSON pointer.
class ScapeReader {
 public:
  ScapeReader(std::string_view bytes, std::string_view file, Diagnostics& d) : bytes_(bytes), file_(file), d_(d) {}

  std::optional<JsonDocument> Header();
  bool Counts(const JsonDocument& header, const Limits& limits, internal::ScapeCounts& counts);
  bool Arrays(const JsonDocument& header, const internal::ScapeCounts& counts, std::vector<ArrayPlace>& places);
  bool ReadSkeleton(const JsonDocument& header, const internal::ScapeCounts& counts, Skeleton& skeleton);
  bool ReadParts(const JsonDocument& header, const internal::ScapeCounts& counts, std::vector<ScapePart>& parts);
  void Decode(std::span<const ArrayPlace> places, ScapeModel& model) const;
  void Locate(const ScapeModelIssue& issue, std::span<const ArrayPlace> places);

  bool Fail(DiagCode code, SourceLocation where, std::string message) {
    d_.Error(code, std::move(where), std::move(message));
    return false;
  }
  bool FailAt(const std::string& pointer, std::string message) {
    return Fail(DiagCode::kBodyModelFormat, SourceLocation::Json(file_, pointer), std::move(message));
  }

 private:
  const JsonDocument* Member(const JsonDocument& object, const char* key, const std::string& pointer);
  std::optional<uint64_t> Unsigned(const JsonDocument& object, const char* key, const std::string& pointer);
  std::optional<int32_t> Int32(const JsonDocument& value, const std::string& pointer);
  std::optional<std::string> String(const JsonDocument& object, const char* key, const std::string& pointer);
  bool Numbers(const JsonDocument& object, const char* key, const std::string& pointer, std::span<double> out);
  const JsonDocument* List(const JsonDocument& object, const char* key, const std::string& pointer, uint64_t count,
                           const char* what);
  bool Coordinates(const JsonDocument& skeleton, CoordinateSystem& coords);
  // A string member that must name one of `values` (by `name_of`); the value into `out`.
  template <class T, class NameOf>
  bool Choice(const JsonDocument& object, const char* key, const std::string& pointer, const std::vector<T>& values,
              const NameOf& name_of, T& out) {
    const std::optional<std::string> name = String(object, key, pointer);
    if (!name) return false;
    for (const T& v : values) {
      if (name_of(v) != *name) continue;
      out = v;
      return true;
    }
    return FailAt(JsonPointerAppend(pointer, key), "unknown value '" + *name + "'");
  }

  std::string_view bytes_;
  std::string file_;
  uint64_t header_end_ = 0;  // where the JSON header ends
  Diagnostics& d_;
};

const JsonDocument* ScapeReader::Member(const JsonDocument& object, const char* key, const std::string& pointer) {
  if (!object.is_object() || !object.contains(key)) {  // located where the member should be
    FailAt(JsonPointerAppend(pointer, key), std::string("missing member '") + key + "'");
    return nullptr;
  }
  return &object[key];
}

std::optional<uint64_t> ScapeReader::Unsigned(const JsonDocument& object, const char* key, const std::string& pointer) {
  const JsonDocument* v = Member(object, key, pointer);
  if (!v) return std::nullopt;
  if (!v->is_number_unsigned()) {
    FailAt(JsonPointerAppend(pointer, key), "expected a non-negative integer");
    return std::nullopt;
  }
  return v->get<uint64_t>();
}

std::optional<int32_t> ScapeReader::Int32(const JsonDocument& value, const std::string& pointer) {
  if (!value.is_number_integer() || value.get<int64_t>() < std::numeric_limits<int32_t>::min() ||
      value.get<int64_t>() > std::numeric_limits<int32_t>::max()) {
    FailAt(pointer, "expected a 32-bit integer");
    return std::nullopt;
  }
  return static_cast<int32_t>(value.get<int64_t>());
}

std::optional<std::string> ScapeReader::String(const JsonDocument& object, const char* key,
                                               const std::string& pointer) {
  const JsonDocument* v = Member(object, key, pointer);
  if (!v) return std::nullopt;
  if (!v->is_string()) {
    FailAt(JsonPointerAppend(pointer, key), "expected a string");
    return std::nullopt;
  }
  return v->get<std::string>();
}

bool ScapeReader::Numbers(const JsonDocument& object, const char* key, const std::string& pointer,
                          std::span<double> out) {
  const JsonDocument* v = Member(object, key, pointer);
  if (!v) return false;
  if (!v->is_array() || v->size() != out.size()) {
    return FailAt(JsonPointerAppend(pointer, key), "expected an array of " + std::to_string(out.size()) + " numbers");
  }
  for (size_t i = 0; i < out.size(); ++i) {
    if (!(*v)[i].is_number())
      return FailAt(JsonPointerAppend(pointer, key) + "/" + std::to_string(i), "expected a number");
    out[i] = (*v)[i].get<double>();
  }
  return true;
}

const JsonDocument* ScapeReader::List(const JsonDocument& object, const char* key, const std::string& pointer,
                                      uint64_t count, const char* what) {
  const JsonDocument* v = Member(object, key, pointer);
  if (!v) return nullptr;
  if (!v->is_array() || v->size() != count) {
    FailAt(JsonPointerAppend(pointer, key), std::string("expected an array of ") + std::to_string(count) + " " + what +
                                                " (as counts say)" +
                                                (v->is_array() ? ", found " + std::to_string(v->size()) : ""));
    return nullptr;
  }
  return v;
}

std::optional<JsonDocument> ScapeReader::Header() {
  if (bytes_.size() < internal::kScapePreambleBytes ||
      std::memcmp(bytes_.data(), internal::kScapeMagic, sizeof internal::kScapeMagic) != 0) {
    Fail(DiagCode::kBodyModelFormat, SourceLocation::Byte(file_, 0),
         "not a .scape file: it must begin with \"MOCSCAPE\"");
    return std::nullopt;
  }
  const uint64_t length = internal::LoadLittleEndian(bytes_.data() + 8, 8);
  if (length > bytes_.size() - internal::kScapePreambleBytes) {
    Fail(DiagCode::kBodyModelFormat, SourceLocation::Byte(file_, 8),
         "header length " + std::to_string(length) + " runs past the end of the file (" +
             std::to_string(bytes_.size()) + " bytes)");
    return std::nullopt;
  }
  header_end_ = internal::kScapePreambleBytes + length;
  Diagnostics json;
  std::optional<JsonDocument> doc =
      ParseJsonObject(bytes_.substr(internal::kScapePreambleBytes, length), file_, DiagCode::kBodyModelFormat, json);
  for (Diagnostic d : json.items()) {  // offsets into the header -> offsets into the file
    if (d.where.has_byte_offset) {
      d.where.byte_offset += internal::kScapePreambleBytes;
      d.where.line = d.where.column = 0;
    }
    d_.Report(std::move(d));
  }
  if (!doc) return std::nullopt;
  const std::optional<std::string> format = String(*doc, "format", "");
  if (!format) return std::nullopt;
  if (*format != internal::kScapeFormatName) {
    FailAt("/format", "format '" + *format + "' is not '" + internal::kScapeFormatName + "'");
    return std::nullopt;
  }
  const JsonDocument* version = Member(*doc, "version", "");
  if (!version) return std::nullopt;
  if (!version->is_number_integer() || version->get<int64_t>() != kScapeFileVersion) {
    Fail(DiagCode::kBodyModelVersion, SourceLocation::Json(file_, "/version"),
         "version " + version->dump() + " is not supported (this build reads version " +
             std::to_string(kScapeFileVersion) + ")" +
             (version->is_number_integer() && version->get<int64_t>() == 1 ? "; version 1 measured twists against the parent joint: train the model again"
                                           : ""));
    return std::nullopt;
  }
  return doc;
}

bool ScapeReader::Counts(const JsonDocument& header, const Limits& limits, internal::ScapeCounts& counts) {
  const JsonDocument* c = Member(header, "counts", "");
  if (!c) return false;
  const char* names[] = {"vertices", "triangles", "parts", "joints", "shape_components"};
  uint64_t* values[] = {&counts.vertices, &counts.triangles, &counts.parts, &counts.joints, &counts.shape_components};
  for (size_t i = 0; i < 5; ++i) {
    const std::optional<uint64_t> v = Unsigned(*c, names[i], "/counts");
    if (!v) return false;
    *values[i] = *v;
  }
  if (counts.vertices > UINT32_MAX) return FailAt("/counts/vertices", "more vertices than 32-bit indices can address");
  if (counts.joints > limits.max_joints) {
    return Fail(DiagCode::kLimitExceeded, SourceLocation::Json(file_, "/counts/joints"),
                std::to_string(counts.joints) + " joints exceed the limit of " + std::to_string(limits.max_joints));
  }
  return true;
}

bool ScapeReader::Arrays(const JsonDocument& header, const internal::ScapeCounts& counts,
                         std::vector<ArrayPlace>& places) {
  const JsonDocument* arrays = Member(header, "arrays", "");
  if (!arrays) return false;
  uint64_t end = header_end_;
  const uint64_t size = bytes_.size();
  for (size_t a = 0; a < kScapeArrayCount; ++a) {
    const internal::ScapeArrayInfo& info = kScapeArrays[a];
    const std::string at = JsonPointerAppend("/arrays", info.name);
    const JsonDocument* entry = Member(*arrays, info.name, "/arrays");
    if (!entry) return false;
    const std::optional<std::string> type = String(*entry, "type", at);
    const std::optional<uint64_t> offset = type ? Unsigned(*entry, "offset", at) : std::nullopt;
    const std::optional<uint64_t> length = offset ? Unsigned(*entry, "length", at) : std::nullopt;
    if (!length) return false;
    const char* expected_type = info.type == internal::ScapeValueType::kF64 ? "f64" : "u32";
    if (*type != expected_type) return FailAt(at + "/type", "type '" + *type + "' is not '" + expected_type + "'");
    const std::optional<uint64_t> expected = internal::ArrayBytes(a, counts);
    if (!expected || *length != *expected) {
      return FailAt(at + "/length",
                    "length " + std::to_string(*length) + " disagrees with the counts, which give " +
                        (expected ? std::to_string(*expected) + " bytes" : std::string("more than 2^64 bytes")));
    }
    if (*offset < end) {
      return FailAt(at + "/offset", "offset " + std::to_string(*offset) + " lies inside the " +
                                        (a == 0 ? std::string("header") : std::string(kScapeArrays[a - 1].name)) +
                                        ", which ends at " + std::to_string(end));
    }
    if (*offset > size || *length > size - *offset) {
      return FailAt(at + "/offset", "bytes " + std::to_string(*offset) + " + " + std::to_string(*length) +
                                        " run past the end of the file (" + std::to_string(size) + " bytes)");
    }
    places.push_back({*offset, *length});
    end = *offset + *length;
  }
  if (end != size) {
    return Fail(DiagCode::kBodyModelFormat, SourceLocation::Byte(file_, end),
                std::to_string(size - end) + " bytes after the last array");
  }
  return true;
}

bool ScapeReader::Coordinates(const JsonDocument& skeleton, CoordinateSystem& coords) {
  const std::string at = "/skeleton/coordinates";
  const JsonDocument* c = Member(skeleton, "coordinates", "/skeleton");
  if (!c) return false;
  const JsonDocument* unit = Member(*c, "meters_per_unit", at);
  if (!unit) return false;
  if (!unit->is_number() || !(unit->get<double>() >= 0))
    return FailAt(at + "/meters_per_unit", "expected a number >= 0");
  coords.meters_per_unit = unit->get<double>();
  const std::vector<Origin> origins = {Origin::kUnknown, Origin::kDeclared, Origin::kOption, Origin::kInferred};
  const std::vector<Axis> axes = {Axis::kPosX, Axis::kNegX, Axis::kPosY, Axis::kNegY, Axis::kPosZ, Axis::kNegZ};
  auto origin_name = [](Origin o) { return std::string(OriginName(o)); };
  auto axis_name = [](Axis a) { return std::string(AxisName(a)); };
  auto hand_name = [](Handedness h) { return std::string(h == Handedness::kRight ? "right" : "left"); };
  if (!Choice(*c, "unit_origin", at, origins, origin_name, coords.unit_origin) ||
      !Choice(*c, "axes_origin", at, origins, origin_name, coords.axes_origin) ||
      !Choice(*c, "up", at, axes, axis_name, coords.axes.up) ||
      !Choice(*c, "forward", at, axes, axis_name, coords.axes.forward) ||
      !Choice(*c, "handedness", at, {Handedness::kRight, Handedness::kLeft}, hand_name, coords.axes.handedness)) {
    return false;
  }
  if (!coords.axes.valid()) return FailAt(at, "up and forward lie on one axis");
  return true;
}

bool ScapeReader::ReadSkeleton(const JsonDocument& header, const internal::ScapeCounts& counts, Skeleton& skeleton) {
  const JsonDocument* s = Member(header, "skeleton", "");
  if (!s || !Coordinates(*s, skeleton.coords)) return false;
  const JsonDocument* joints = List(*s, "joints", "/skeleton", counts.joints, "joints");
  if (!joints) return false;
  for (size_t j = 0; j < joints->size(); ++j) {
    const std::string at = "/skeleton/joints/" + std::to_string(j);
    const JsonDocument& joint = (*joints)[j];
    const std::optional<std::string> name = String(joint, "name", at);
    const JsonDocument* parent_value = name ? Member(joint, "parent", at) : nullptr;
    const std::optional<int32_t> parent = parent_value ? Int32(*parent_value, at + "/parent") : std::nullopt;
    double t[3], r[4], scale[3];
    if (!parent || !Numbers(joint, "translation", at, t) || !Numbers(joint, "rotation", at, r) ||
        !Numbers(joint, "scale", at, scale)) {
      return false;
    }
    Transform rest;
    rest.translation = Vec3(t[0], t[1], t[2]);
    rest.rotation = QuatFromXYZW(r[0], r[1], r[2], r[3]);
    rest.scale = Vec3(scale[0], scale[1], scale[2]);
    skeleton.AddJoint(*name, *parent, rest);
  }
  const JsonDocument* ends = Member(*s, "end_sites", "/skeleton");
  if (!ends) return false;
  if (!ends->is_array()) return FailAt("/skeleton/end_sites", "expected an array");
  for (size_t e = 0; e < ends->size(); ++e) {
    const std::string at = "/skeleton/end_sites/" + std::to_string(e);
    const JsonDocument& end = (*ends)[e];
    const JsonDocument* parent_value = Member(end, "parent", at);
    const std::optional<int32_t> parent = parent_value ? Int32(*parent_value, at + "/parent") : std::nullopt;
    const std::optional<std::string> name = parent ? String(end, "name", at) : std::nullopt;
    double offset[3];
    if (!name || !Numbers(end, "offset", at, offset)) return false;
    skeleton.end_sites.push_back({*parent, Vec3(offset[0], offset[1], offset[2]), *name});
  }
  return true;
}

bool ScapeReader::ReadParts(const JsonDocument& header, const internal::ScapeCounts& counts,
                            std::vector<ScapePart>& parts) {
  const JsonDocument* list = List(header, "parts", "", counts.parts, "parts");
  if (!list) return false;
  for (size_t p = 0; p < list->size(); ++p) {
    const std::string at = "/parts/" + std::to_string(p);
    const JsonDocument& part = (*list)[p];
    const std::optional<std::string> name = String(part, "name", at);
    const JsonDocument* driving = name ? Member(part, "driving_joint", at) : nullptr;
    const std::optional<int32_t> joint = driving ? Int32(*driving, at + "/driving_joint") : std::nullopt;
    const JsonDocument* regression = joint ? Member(part, "regression_joints", at) : nullptr;
    if (!regression) return false;
    if (!regression->is_array() || regression->size() != 2)
      return FailAt(at + "/regression_joints", "expected an array of 2 joint indices");
    ScapePart out{*name, *joint, {-1, -1}};
    for (size_t i = 0; i < 2; ++i) {
      const std::optional<int32_t> r = Int32((*regression)[i], at + "/regression_joints/" + std::to_string(i));
      if (!r) return false;
      out.regression_joints[i] = *r;
    }
    parts.push_back(std::move(out));
  }
  return true;
}

void ScapeReader::Decode(std::span<const ArrayPlace> places, ScapeModel& model) const {
  const bool little = std::endian::native == std::endian::little;
  for (size_t a = 0; a < kScapeArrayCount; ++a) {
    const char* from = bytes_.data() + places[a].offset;
    const auto ref = internal::ArrayOf(model, a);
    if (ref.f64) {
      ref.f64->resize(places[a].length / 8);
      if (little)
        std::memcpy(ref.f64->data(), from, places[a].length);
      else
        for (size_t i = 0; i < ref.f64->size(); ++i)
          (*ref.f64)[i] = std::bit_cast<double>(internal::LoadLittleEndian(from + 8 * i, 8));
    } else {
      ref.u32->resize(places[a].length / 4);
      if (little)
        std::memcpy(ref.u32->data(), from, places[a].length);
      else
        for (size_t i = 0; i < ref.u32->size(); ++i)
          (*ref.u32)[i] = static_cast<uint32_t>(internal::LoadLittleEndian(from + 4 * i, 4));
    }
  }
}

void ScapeReader::Locate(const ScapeModelIssue& issue, std::span<const ArrayPlace> places) {
  if (issue.field == ScapeField::kSkeleton) {
    Fail(DiagCode::kBodyModelData, SourceLocation::Json(file_, "/skeleton"), issue.message);
    return;
  }
  if (issue.field == ScapeField::kParts) {
    Fail(DiagCode::kBodyModelData, SourceLocation::Json(file_, "/parts/" + std::to_string(issue.element)),
         issue.message);
    return;
  }
  for (size_t a = 0; a < kScapeArrayCount; ++a) {
    if (kScapeArrays[a].field != issue.field) continue;
    const uint64_t at = places[a].offset + issue.element * internal::ValueBytes(kScapeArrays[a].type);
    Fail(DiagCode::kBodyModelData, SourceLocation::Byte(file_, at),
         std::string(kScapeArrays[a].name) + ": " + issue.message);
    return;
  }
}

}  // namespace

ParseResult<ScapeModel> ParseScapeModel(std::string_view bytes, std::string_view file_name, const Limits& limits) {
  ParseResult<ScapeModel> result;
  ScapeReader reader(bytes, file_name, result.diagnostics);
  if (bytes.size() > limits.max_bytes) {
    reader.Fail(DiagCode::kLimitExceeded, SourceLocation::File(file_name),
                "the file has " + std::to_string(bytes.size()) + " bytes, over the limit of " +
                    std::to_string(limits.max_bytes));
    return result;
  }
  const std::optional<JsonDocument> header = reader.Header();
  internal::ScapeCounts counts;
  std::vector<ArrayPlace> places;
  ScapeModel model;
  if (!header || !reader.Counts(*header, limits, counts) || !reader.Arrays(*header, counts, places) ||
      !reader.ReadSkeleton(*header, counts, model.skeleton) || !reader.ReadParts(*header, counts, model.parts)) {
    return result;
  }
  reader.Decode(places, model);
  if (const std::optional<ScapeModelIssue> issue = FindScapeModelIssue(model)) {
    reader.Locate(*issue, places);
    return result;
  }
  result.value = std::move(model);
  return result;
}

ParseResult<ScapeModel> LoadScapeModel(const std::string& path, const Limits& limits) {
  ParseResult<ScapeModel> result;
  const std::optional<std::string> bytes = ReadFileBytes(path, limits.max_bytes, result.diagnostics);
  if (!bytes) return result;
  return ParseScapeModel(*bytes, path, limits);
}

}  // namespace mocap::body
