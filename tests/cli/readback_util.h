// SPDX-License-Identifier: MIT
// Reading what the CLI writes with readers other than the writers' own (issue 13): the model our
// code computes (world poses through `mocap fk`), the Khronos glTF-Validator and three.js
// (scripts/gltf_readback.mjs) for glTF, and decoders of the PC2 and MDD byte layouts written
// here from their descriptions (shared/reference/algorithms.md 6.1, 6.2), not from our readers.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#ifdef MOCAP_HAVE_OPENEXR
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#endif

#include "cli_run.h"
#include "mocap/skeleton/conventions.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skeleton/skeleton.h"
#include "mocap/skeleton/transform.h"
#include "test_math.h"

namespace mocap::test {

// World poses of a motion as `mocap fk` computes them: joints, then End Sites, per sample.
struct FkModel {
  struct Site {
    std::string parent;
    std::vector<Vec3> positions;  // per sample
  };
  std::vector<std::string> joints, parents;  // parents: "" for a root
  std::vector<double> times;
  std::vector<std::vector<Vec3>> positions;  // [sample][joint]
  std::vector<std::vector<Quat>> rotations;  // [sample][joint]
  std::vector<Site> end_sites;
  double extent = 0;  // diagonal of the box around every sampled joint and End Site

  int Joint(const std::string& name) const {
    for (size_t j = 0; j < joints.size(); ++j) {
      if (joints[j] == name) return static_cast<int>(j);
    }
    return -1;
  }
};

inline Vec3 JsonVec3(const nlohmann::json& a) {
  return Vec3(a[0].get<double>(), a[1].get<double>(), a[2].get<double>());
}
inline Quat JsonQuat(const nlohmann::json& a) {
  return QuatFromXYZW(a[0].get<double>(), a[1].get<double>(), a[2].get<double>(), a[3].get<double>());
}

// "t0,t1,..." with every digit, for --times.
inline std::string TimesArg(const std::vector<double>& times) {
  std::string out;
  char buf[32];
  for (double t : times) {
    std::snprintf(buf, sizeof buf, "%.17g", t);
    out += (out.empty() ? "" : ",") + std::string(buf);
  }
  return out;
}

// `mocap fk ARGS` (its mocap schema); a failed run or parse is a test failure and an empty model.
inline FkModel RunFk(const std::string& args) {
  FkModel m;
  const CliRun run = RunMocap("fk " + args);
  EXPECT_EQ(run.code, 0) << "fk " << args << "\n" << run.err;
  const nlohmann::json j = ParseJson(run.out);
  if (run.code != 0 || j.is_discarded()) return m;
  Eigen::AlignedBox3d box;
  for (size_t i = 0; i < j["joints"].size(); ++i) {
    m.joints.push_back(j["joints"][i].get<std::string>());
    m.parents.push_back(j["parents"][i].is_null() ? "" : j["parents"][i].get<std::string>());
  }
  for (const auto& t : j["times"]) m.times.push_back(t.get<double>());
  for (size_t s = 0; s < m.times.size(); ++s) {
    m.positions.emplace_back();
    m.rotations.emplace_back();
    for (const auto& p : j["positions"][s]) box.extend(m.positions.back().emplace_back(JsonVec3(p)));
    for (const auto& q : j["rotations"][s]) m.rotations.back().push_back(JsonQuat(q));
  }
  for (const auto& site : j["end_sites"]) {
    FkModel::Site& e = m.end_sites.emplace_back();
    e.parent = site["parent"].get<std::string>();
    for (const auto& p : site["positions"]) box.extend(e.positions.emplace_back(JsonVec3(p)));
  }
  m.extent = box.isEmpty() ? 0.0 : box.diagonal().norm();
  return m;
}

// Runs scripts/gltf_readback.mjs (validator + three.js) over `requests` (file, sample times);
// one reading per file, in order, or an empty list after a failure.
inline std::vector<nlohmann::json> ReadGltfIndependently(
    const std::filesystem::path& dir,
    const std::vector<std::pair<std::filesystem::path, std::vector<double>>>& requests) {
  nlohmann::json request = nlohmann::json::array();
  for (const auto& [file, times] : requests) request.push_back({{"file", file.string()}, {"times", times}});
  const std::filesystem::path request_file = dir / "gltf_readback_request.json";
  std::ofstream(request_file) << request.dump();
  std::string out;
  const int rc =
      RunCommand("node " + ShellQuote(std::filesystem::path(MOCAP_SOURCE_DIR) / "scripts" / "gltf_readback.mjs") + " " +
                     ShellQuote(request_file),  // its stderr (three.js's warnings, errors) goes to the test log
                 &out);
  const nlohmann::json readings = nlohmann::json::parse(out, nullptr, false);
  EXPECT_EQ(rc, 0) << out.substr(0, 2000);
  EXPECT_TRUE(readings.is_array() && readings.size() == requests.size()) << out.substr(0, 2000);
  if (rc != 0 || !readings.is_array() || readings.size() != requests.size()) return {};
  return std::vector<nlohmann::json>(readings.begin(), readings.end());
}

// The validator reports no error and no warning, and three.js loaded the file.
inline void ExpectCleanReading(const nlohmann::json& reading) {
  SCOPED_TRACE(reading["file"].get<std::string>());
  EXPECT_EQ(reading["validator"]["numErrors"], 0) << reading["validator"]["messages"].dump(1);
  EXPECT_EQ(reading["validator"]["numWarnings"], 0) << reading["validator"]["messages"].dump(1);
  EXPECT_FALSE(reading.contains("error")) << reading.value("error", "");
}

// Index of the glTF node named `name` in a reading, or -1.
inline int NodeNamed(const nlohmann::json& reading, const std::string& name) {
  const nlohmann::json& nodes = reading["nodes"];
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i]["name"].is_string() && nodes[i]["name"] == name) return static_cast<int>(i);
  }
  return -1;
}

// Every joint of `model` is the glTF node of its name with its parent's node as parent, and
// every End Site a flagged child of its joint's node; three.js's world positions (and the
// joints' rotations) at the model's times equal the model's after `scale` (model units to
// the file's) within `position_tolerance` (file units) and `angle_tolerance` (radians).
inline void ExpectNodesMatchModel(const nlohmann::json& reading, const FkModel& model, double scale,
                                  double position_tolerance, double angle_tolerance) {
  SCOPED_TRACE(reading["file"].get<std::string>());
  ASSERT_FALSE(reading.contains("error"));
  ASSERT_FALSE(model.joints.empty());
  ASSERT_EQ(reading["times"].size(), model.times.size());
  std::vector<int> node(model.joints.size());
  for (size_t j = 0; j < model.joints.size(); ++j) {
    node[j] = NodeNamed(reading, model.joints[j]);
    ASSERT_GE(node[j], 0) << "no node " << model.joints[j];
    const nlohmann::json& parent = reading["nodes"][static_cast<size_t>(node[j])]["parent"];
    const int expected = model.parents[j].empty() ? -1 : NodeNamed(reading, model.parents[j]);
    if (expected >= 0) {
      EXPECT_EQ(parent, expected) << model.joints[j];
    } else if (!parent.is_null()) {  // a root may sit under a units node, never under a joint
      EXPECT_LT(model.Joint(reading["nodes"][parent.get<size_t>()]["name"].get<std::string>()), 0) << model.joints[j];
    }
  }
  std::vector<std::vector<int>> sites_of(model.joints.size());  // flagged End Site nodes per joint node
  for (size_t n = 0; n < reading["nodes"].size(); ++n) {
    const nlohmann::json& r = reading["nodes"][n];
    if (!r["extras"].value("mocap_end_site", false) || r["parent"].is_null()) continue;
    for (size_t j = 0; j < node.size(); ++j) {
      if (node[j] == r["parent"].get<int>()) sites_of[j].push_back(static_cast<int>(n));
    }
  }
  std::vector<int> site_node(model.end_sites.size(), -1);
  for (size_t e = 0; e < model.end_sites.size(); ++e) {
    const int j = model.Joint(model.end_sites[e].parent);
    ASSERT_GE(j, 0) << model.end_sites[e].parent;
    ASSERT_FALSE(sites_of[static_cast<size_t>(j)].empty()) << "End Site of " << model.end_sites[e].parent;
    site_node[e] = sites_of[static_cast<size_t>(j)].front();
    sites_of[static_cast<size_t>(j)].erase(sites_of[static_cast<size_t>(j)].begin());
  }
  ErrorStats pos, angle;
  for (size_t s = 0; s < model.times.size(); ++s) {
    const nlohmann::json& p = reading["world_positions"][s];
    const nlohmann::json& q = reading["world_rotations"][s];
    const std::string at = " at t=" + std::to_string(model.times[s]);
    for (size_t j = 0; j < node.size(); ++j) {
      const size_t n = static_cast<size_t>(node[j]);
      pos.Add((JsonVec3(p[n]) - scale * model.positions[s][j]).norm(), model.joints[j] + at);
      angle.Add(RotationAngle(JsonQuat(q[n]), model.rotations[s][j]), model.joints[j] + at);
    }
    for (size_t e = 0; e < site_node.size(); ++e) {
      pos.Add((JsonVec3(p[static_cast<size_t>(site_node[e])]) - scale * model.end_sites[e].positions[s]).norm(),
              "End Site of " + model.end_sites[e].parent + at);
    }
  }
  std::printf(
      "[readback] %s: three.js vs model, %zu samples: max position error %.3g (extent %.3g) at %s, rotation %.3g rad\n",
      std::filesystem::path(reading["file"].get<std::string>()).filename().c_str(), model.times.size(), pos.max,
      model.extent, pos.max_at.c_str(), angle.max);
  EXPECT_LE(pos.max, position_tolerance) << pos.Summary();
  EXPECT_LE(angle.max, angle_tolerance) << angle.Summary();
}

// ---- A mesh to skin -------------------------------------------------------------------------

// A mesh as written to an OBJ: positions as a reader gets them from the text, triangles 0-based.
struct BoneMesh {
  std::vector<float> positions;
  std::vector<uint32_t> triangles;
};

// An OBJ "body" around the bones of `skeleton` at rest (model space, the skeleton's units): per
// bone (parent joint to joint), a closed triangular prism from 20% to 80% of its length whose
// corners lie a tenth of its length from its axis.
inline BoneMesh WriteBoneMeshObj(const std::filesystem::path& path, const Skeleton& skeleton) {
  const std::vector<Mat4> rest = RestModelTransforms(skeleton);
  std::string text = "# bones of the rest pose\n";
  BoneMesh mesh;
  char line[128];
  for (int32_t j = 0; j < skeleton.joint_count(); ++j) {
    const int32_t p = skeleton.parents[static_cast<size_t>(j)];
    if (p < 0) continue;
    const Vec3 a = rest[static_cast<size_t>(p)].topRightCorner<3, 1>(),
               b = rest[static_cast<size_t>(j)].topRightCorner<3, 1>();
    const double length = (b - a).norm();
    if (length <= 0) continue;
    const Vec3 axis = (b - a) / length;
    const Vec3 u = axis.unitOrthogonal(), v = axis.cross(u);
    const auto base = static_cast<uint32_t>(mesh.positions.size() / 3);
    for (const double along : {0.2, 0.8}) {
      for (int k = 0; k < 3; ++k) {
        const double angle = 2 * kPi * k / 3;
        const Vec3 x = a + along * (b - a) + 0.1 * length * (std::cos(angle) * u + std::sin(angle) * v);
        std::snprintf(line, sizeof line, "%.9g %.9g %.9g", x.x(), x.y(), x.z());
        text += "v " + std::string(line) + "\n";
        char* end = line;
        for (int c = 0; c < 3; ++c) mesh.positions.push_back(std::strtof(end, &end));
      }
    }
    const uint32_t faces[8][3] = {{0, 2, 1}, {3, 4, 5}, {0, 1, 4}, {0, 4, 3},
                                  {1, 2, 5}, {1, 5, 4}, {2, 0, 3}, {2, 3, 5}};
    for (const auto& f : faces) {
      for (uint32_t c : f) mesh.triangles.push_back(base + c);
      std::snprintf(line, sizeof line, "f %u %u %u\n", base + f[0] + 1, base + f[1] + 1, base + f[2] + 1);
      text += line;
    }
  }
  std::ofstream(path) << text;
  return mesh;
}

// ---- PC2 and MDD, decoded from the byte layouts ----------------------------------------------

// Reads 4 bytes at `at` as little- or big-endian.
inline uint32_t Bytes4(const std::string& b, size_t at, bool big_endian) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) {
    const uint32_t byte = static_cast<uint8_t>(b[at + static_cast<size_t>(big_endian ? i : 3 - i)]);
    v = v << 8 | byte;
  }
  return v;
}
inline float Float4(const std::string& b, size_t at, bool big_endian) {
  const uint32_t bits = Bytes4(b, at, big_endian);
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

struct DecodedCache {
  // PC2: start frame and sample rate; MDD: frame times (seconds).
  float start_frame = 0, sample_rate = 0;
  std::vector<float> times_s;
  uint32_t points = 0, samples = 0;
  std::vector<float> positions;  // samples x points x 3
};

// PC2: "POINTCACHE2\0", int32 version 1, int32 points, float start frame, float sample rate,
// int32 samples, then the positions, all little-endian. Empty `error` when the bytes are one.
inline DecodedCache DecodePc2(const std::string& b, std::string& error) {
  DecodedCache c;
  if (b.size() < 32 || std::memcmp(b.data(), "POINTCACHE2\0", 12) != 0) {
    error = "no PC2 signature";
    return c;
  }
  if (Bytes4(b, 12, false) != 1) {
    error = "PC2 version is not 1";
    return c;
  }
  c.points = Bytes4(b, 16, false);
  c.start_frame = Float4(b, 20, false);
  c.sample_rate = Float4(b, 24, false);
  c.samples = Bytes4(b, 28, false);
  if (b.size() != 32 + uint64_t{12} * c.points * c.samples) {
    error = "PC2 size differs from its header";
    return c;
  }
  for (size_t at = 32; at < b.size(); at += 4) c.positions.push_back(Float4(b, at, false));
  return c;
}

// MDD: int32 frames, int32 points, float times[frames], then the positions, all big-endian.
inline DecodedCache DecodeMdd(const std::string& b, std::string& error) {
  DecodedCache c;
  if (b.size() < 8) {
    error = "MDD shorter than its header";
    return c;
  }
  c.samples = Bytes4(b, 0, true);
  c.points = Bytes4(b, 4, true);
  if (b.size() != 8 + uint64_t{4} * c.samples + uint64_t{12} * c.points * c.samples) {
    error = "MDD size differs from its header";
    return c;
  }
  for (size_t f = 0; f < c.samples; ++f) c.times_s.push_back(Float4(b, 8 + 4 * f, true));
  for (size_t at = 8 + 4 * size_t{c.samples}; at < b.size(); at += 4) c.positions.push_back(Float4(b, at, true));
  return c;
}

#ifdef MOCAP_HAVE_OPENEXR
// ---- OpenEXR, read with its own API ----------------------------------------------------------

struct ExrImage {
  int width = 0, height = 0;
  std::vector<std::string> channels;  // as the header lists them
  std::vector<Imf::PixelType> types;  // per channel
  std::vector<float> rgb;             // R, G, B per texel, scanline 0 first
};

// The R, G and B channels of `path` as float, through Imf::InputFile. Empty `error` on success.
inline ExrImage ReadExrRgb(const std::filesystem::path& path, std::string& error) {
  ExrImage image;
  try {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i window = file.header().dataWindow();
    image.width = window.max.x - window.min.x + 1;
    image.height = window.max.y - window.min.y + 1;
    for (auto it = file.header().channels().begin(); it != file.header().channels().end(); ++it) {
      image.channels.push_back(it.name());
      image.types.push_back(it.channel().type);
    }
    image.rgb.assign(size_t{3} * static_cast<size_t>(image.width) * static_cast<size_t>(image.height), 0.f);
    const size_t row = size_t{3} * sizeof(float) * static_cast<size_t>(image.width);
    char* origin = reinterpret_cast<char*>(image.rgb.data()) -
                   static_cast<ptrdiff_t>(window.min.y) * static_cast<ptrdiff_t>(row) -
                   static_cast<ptrdiff_t>(window.min.x) * static_cast<ptrdiff_t>(3 * sizeof(float));
    Imf::FrameBuffer frame;
    const char* names[3] = {"R", "G", "B"};
    for (size_t c = 0; c < 3; ++c)
      frame.insert(names[c], Imf::Slice(Imf::FLOAT, origin + c * sizeof(float), 3 * sizeof(float), row));
    file.setFrameBuffer(frame);
    file.readPixels(window.min.y, window.max.y);
  } catch (const std::exception& e) {
    error = e.what();
  }
  return image;
}
#endif  // MOCAP_HAVE_OPENEXR

}  // namespace mocap::test
