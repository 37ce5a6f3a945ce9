// SPDX-License-Identifier: MIT
// SHA-256 (FIPS 180-4), for provenance hashes of input files.
#pragma once

#include <string>
#include <string_view>

namespace mocap {

// SHA-256 of `bytes` as 64 lower-case hex digits (with the CPU's SHA extensions where it has them).
std::string Sha256Hex(std::string_view bytes);

// The same from the portable rounds alone, which Sha256Hex uses on CPUs without the extensions
// (for tests that compare the two).
std::string Sha256HexPortable(std::string_view bytes);

}  // namespace mocap
