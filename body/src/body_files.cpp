// SPDX-License-Identifier: MIT
// The body commands' small files (body_files.h).
#include "mocap/body/body_files.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "mocap/base/json_document.h"

namespace mocap::body {
namespace {

// An error at JSON pointer `pointer` of `file_name`; returns the empty result.
template <class T>
ParseResult<T> Fail(ParseResult<T>& r, DiagCode code, std::string_view file_name, const std::string& pointer,
                    const std::string& message) {
  r.diagnostics.Error(code, SourceLocation::Json(file_name, pointer), message);
  r.value.reset();
  return std::move(r);
}

// `count` finite numbers at `v` into `out`; else the pointer of the first that is not one ("" when
// `v` is not an array of `count`).
std::optional<std::string> Numbers(const JsonDocument& v, size_t count, double* out) {
  if (!v.is_array() || v.size() != count) return "";
  for (size_t i = 0; i < count; ++i) {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>())) return "/" + std::to_string(i);
    out[i] = v[i].get<double>();
  }
  return std::nullopt;
}

// A unit quaternion [w, x, y, z] (|q| within `tolerance` of 1), normalized.
std::optional<Quat> UnitQuaternion(const JsonDocument& v, double tolerance) {
  double q[4];
  if (Numbers(v, 4, q)) return std::nullopt;
  const Quat r = QuatFromWXYZ(q[0], q[1], q[2], q[3]);
  if (!(std::abs(r.norm() - 1) <= tolerance)) return std::nullopt;
  return r.normalized();
}

bool EndsWithCons(std::string_view name) {
  if (name.size() < 5) return false;
  std::string ext(name.substr(name.size() - 5));
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".cons";
}

// A non-negative integer that fits 32 bits, the whole of `token`.
bool ParseIndex(std::string_view token, uint32_t& out) {
  const auto r = std::from_chars(token.data(), token.data() + token.size(), out);
  return r.ec == std::errc() && r.ptr == token.data() + token.size();
}

ParseResult<VertexPairs> ParseCons(std::string_view text, std::string_view path) {
  ParseResult<VertexPairs> result;
  Diagnostics& d = result.diagnostics;
  VertexPairs out;
  size_t expected = 0;
  bool have_count = false;
  uint32_t line_no = 0;
  for (size_t pos = 0; pos < text.size();) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    const std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    std::vector<std::pair<std::string_view, uint32_t>> tokens;  // and their columns
    const auto separator = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == ','; };
    for (size_t i = 0; i < line.size();) {
      while (i < line.size() && separator(line[i])) ++i;
      const size_t b = i;
      while (i < line.size() && !separator(line[i])) ++i;
      if (i > b) tokens.emplace_back(line.substr(b, i - b), static_cast<uint32_t>(b + 1));
    }
    if (tokens.empty()) continue;
    const size_t want = have_count ? 2 : 1;
    std::array<uint32_t, 2> v{};
    for (size_t k = 0; k < tokens.size(); ++k) {
      if (k >= want || !ParseIndex(tokens[k].first, v[k])) {
        d.Error(DiagCode::kInvalidArgument, SourceLocation::Text(path, line_no, tokens[k].second),
                k >= want ? "unexpected '" + std::string(tokens[k].first) + "'"
                          : "expected a vertex index, found '" + std::string(tokens[k].first) + "'");
        return result;
      }
    }
    if (tokens.size() < want) {
      d.Error(DiagCode::kInvalidArgument, SourceLocation::Text(path, line_no, static_cast<uint32_t>(line.size() + 1)),
              "expected 'source, target'");
      return result;
    }
    if (!have_count) {
      expected = v[0];
      have_count = true;
      continue;
    }
    out.pairs.push_back(v);
    out.where.push_back(SourceLocation::Text(path, line_no, tokens[0].second));
  }
  if (!have_count || out.pairs.size() != expected) {
    d.Error(DiagCode::kInvalidArgument, SourceLocation::Text(path, std::max(line_no, 1u), 1),
            "the first line announces " + std::to_string(expected) + " pairs, the file has " +
                std::to_string(out.pairs.size()));
    return result;
  }
  result.value = std::move(out);
  return result;
}

ParseResult<VertexPairs> ParsePairsJson(std::string_view text, std::string_view path) {
  ParseResult<VertexPairs> result;
  const std::optional<JsonDocument> doc = ParseJsonObject(text, path, DiagCode::kInvalidArgument, result.diagnostics);
  if (!doc) return result;
  const auto bad = [&](const std::string& pointer, const std::string& message) {
    return Fail(result, DiagCode::kInvalidArgument, path, pointer, message);
  };
  if (!doc->contains("pairs") || !(*doc)["pairs"].is_array()) return bad("", "expected a member \"pairs\": [[a, b], ...]");
  VertexPairs out;
  const JsonDocument& pairs = (*doc)["pairs"];
  for (size_t i = 0; i < pairs.size(); ++i) {
    const std::string pointer = "/pairs/" + std::to_string(i);
    const JsonDocument& p = pairs[i];
    if (!p.is_array() || p.size() != 2) return bad(pointer, "expected a pair [a, b]");
    std::array<uint32_t, 2> v{};
    for (size_t k = 0; k < 2; ++k) {
      if (!p[k].is_number_unsigned() || p[k].get<uint64_t>() > UINT32_MAX)
        return bad(pointer + "/" + std::to_string(k), "expected a vertex index (an integer >= 0)");
      v[k] = p[k].get<uint32_t>();
    }
    out.pairs.push_back(v);
    out.where.push_back(SourceLocation::Json(path, pointer));
  }
  result.value = std::move(out);
  return result;
}

}  // namespace

ParseResult<ScapeCoefficients> ParseScapeCoefficients(std::string_view text, std::string_view file_name) {
  ParseResult<ScapeCoefficients> result;
  const std::optional<JsonDocument> doc = ParseJsonObject(text, file_name, DiagCode::kBodyCoefficients, result.diagnostics);
  if (!doc) return result;
  const auto bad = [&](const std::string& pointer, const std::string& message) {
    return Fail(result, DiagCode::kBodyCoefficients, file_name, pointer, message);
  };
  ScapeCoefficients c;
  if (!doc->contains("shape") || !(*doc)["shape"].is_array()) return bad("/shape", "expected {\"shape\": [numbers]}");
  const JsonDocument& shape = (*doc)["shape"];
  for (size_t i = 0; i < shape.size(); ++i) {
    if (!shape[i].is_number() || !std::isfinite(shape[i].get<double>()))
      return bad("/shape/" + std::to_string(i), "not a finite number");
    c.shape.push_back(shape[i].get<double>());
  }
  if (doc->contains("placement")) {
    const JsonDocument& p = (*doc)["placement"];
    if (!p.is_object()) return bad("/placement", "expected {\"rotation\", \"translation\", \"centre\"}");
    const std::pair<const char*, size_t> members[] = {{"rotation", 9}, {"translation", 3}, {"centre", 3}};
    double values[15];
    size_t at = 0;
    for (const auto& [name, count] : members) {
      const std::string pointer = std::string("/placement/") + name;
      if (!p.contains(name)) return bad(pointer, "missing member '" + std::string(name) + "'");
      if (const auto wrong = Numbers(p[name], count, values + at))
        return bad(pointer + *wrong, wrong->empty() ? "expected " + std::to_string(count) + " numbers" : "not a finite number");
      at += count;
    }
    BodyPlacement placement;
    placement.rotation = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(values);
    placement.translation = Vec3(values[9], values[10], values[11]);
    placement.centre = Vec3(values[12], values[13], values[14]);
    if (!((placement.rotation.transpose() * placement.rotation - Mat3::Identity()).norm() < 1e-6) ||
        !(placement.rotation.determinant() > 0))
      return bad("/placement/rotation", "not a rotation matrix");
    c.placement = placement;
  }
  if (doc->contains("pose")) {
    const JsonDocument& p = (*doc)["pose"];
    if (!p.is_object() || !p.contains("joints") || !p["joints"].is_array())
      return bad("/pose/joints", "expected the joint names");
    if (!p.contains("rotations") || !p["rotations"].is_array() || p["rotations"].size() != p["joints"].size())
      return bad("/pose/rotations", "expected one rotation [w, x, y, z] per joint (" +
                                        std::to_string(p["joints"].size()) + ")");
    for (size_t i = 0; i < p["joints"].size(); ++i) {
      const JsonDocument& name = p["joints"][i];
      if (!name.is_string()) return bad("/pose/joints/" + std::to_string(i), "expected a joint name");
      const std::optional<Quat> q = UnitQuaternion(p["rotations"][i], 1e-6);
      if (!q) return bad("/pose/rotations/" + std::to_string(i), "not a unit quaternion [w, x, y, z]");
      c.pose_joints.push_back(name.get<std::string>());
      c.pose_rotations.push_back(*q);
    }
  }
  result.value = std::move(c);
  return result;
}

ParseResult<VertexPairs> ParseVertexPairs(std::string_view text, std::string_view file_name) {
  return EndsWithCons(file_name) ? ParseCons(text, file_name) : ParsePairsJson(text, file_name);
}

ParseResult<SynthManifest> ParseSynthManifest(std::string_view text, std::string_view file_name) {
  ParseResult<SynthManifest> result;
  const std::optional<JsonDocument> doc = ParseJsonObject(text, file_name, DiagCode::kBodyManifest, result.diagnostics);
  if (!doc) return result;
  const auto bad = [&](const std::string& pointer, const std::string& message) {
    return Fail(result, DiagCode::kBodyManifest, file_name, pointer, message);
  };
  if (!doc->contains("poses") || !(*doc)["poses"].is_array() || !doc->contains("joints") || !(*doc)["joints"].is_array())
    return bad("", "not a mocap scape synth manifest (JSON with /joints and /poses arrays)");
  SynthManifest m;
  if (doc->contains("makehuman")) {
    if (!(*doc)["makehuman"].is_string()) return bad("/makehuman", "expected the MakeHuman folder's path");
    m.makehuman = (*doc)["makehuman"].get<std::string>();
  }
  const JsonDocument& joints = (*doc)["joints"];
  for (size_t j = 0; j < joints.size(); ++j) {
    if (!joints[j].is_string()) return bad("/joints/" + std::to_string(j), "expected a joint name");
    m.joints.push_back(joints[j].get<std::string>());
  }
  const JsonDocument& poses = (*doc)["poses"];
  for (size_t i = 0; i < poses.size(); ++i) {
    const std::string where = "/poses/" + std::to_string(i);
    const JsonDocument& e = poses[i];
    if (!e.is_object() || !e.contains("file") || !e["file"].is_string())
      return bad(where + "/file", "expected the pose's file name");
    SynthManifestPose pose{e["file"].get<std::string>(), {}, i};
    if (e.contains("rotations")) {
      const JsonDocument& r = e["rotations"];
      if (!r.is_array() || r.size() != m.joints.size())
        return bad(where + "/rotations", "expected " + std::to_string(m.joints.size()) + " rotations [w, x, y, z]");
      for (size_t j = 0; j < r.size(); ++j) {
        const std::optional<Quat> q = UnitQuaternion(r[j], 1e-3);
        if (!q) return bad(where + "/rotations/" + std::to_string(j), "not a unit quaternion [w, x, y, z]");
        pose.rotations.push_back(*q);
      }
    }
    m.poses.push_back(std::move(pose));
  }
  result.value = std::move(m);
  return result;
}

}  // namespace mocap::body
