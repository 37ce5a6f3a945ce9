// SPDX-License-Identifier: MIT
// SHA-256 (FIPS 180-4), for provenance hashes of input files.
#pragma once

#include <string>
#include <string_view>

namespace mocap {

// SHA-256 of `bytes` as 64 lower-case hex digits.
std::string Sha256Hex(std::string_view bytes);

}  // namespace mocap
