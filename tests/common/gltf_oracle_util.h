// SPDX-License-Identifier: MIT
// The three.js glTF oracles in shared/oracles/gltf: where they are, how closely we must match
// them, and their vectors as Vec3.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mocap/skeleton/conventions.h"
#include "test_data.h"

namespace mocap::test {

// three.js vs an independent float64 evaluation agree to 4.3e-5 (oracle README); SimpleSkin's
// non-unit rotation keys (three.js does not normalize them) need 1e-3.
inline constexpr double kOraclePosTol = 1e-4;
inline constexpr double kSimpleSkinTol = 1e-3;
// Rotation: geodesic angle; the oracle's rotation agreement is 1e-4 degrees, SimpleSkin 0.017.
inline constexpr double kOracleAngleTolRad = 1e-4;
inline constexpr double kSimpleSkinAngleTolRad = 1e-3;

// Whether the oracle's `data` file (path below shared/data) needs the SimpleSkin tolerances.
inline bool IsSimpleSkin(const std::string& data) { return data.find("SimpleSkin") != std::string::npos; }

// Every oracle file, sorted.
inline std::vector<std::filesystem::path> GltfOracleFiles() {
  return FilesWithExtension(SharedOracles() / "gltf", ".json");
}

inline Vec3 ToVec3(const nlohmann::json& a) { return Vec3(a[0].get<double>(), a[1].get<double>(), a[2].get<double>()); }

}  // namespace mocap::test
