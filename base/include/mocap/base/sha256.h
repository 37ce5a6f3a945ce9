// SPDX-License-Identifier: MIT
// SHA-256 (FIPS 180-4), for provenance hashes of input files.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace mocap {

// SHA-256 of bytes given in pieces (with the CPU's SHA extensions where it has them): for bytes
// read a window at a time.
class Sha256 {
 public:
  using Blocks = void (*)(std::array<uint32_t, 8>& state, const unsigned char* blocks, size_t count);

  Sha256();
  void Update(std::string_view bytes);
  // The digest of everything given, as 64 lower-case hex digits; the hasher is spent after it.
  std::string FinishHex();

 private:
  explicit Sha256(Blocks blocks);
  friend std::string Sha256HexPortable(std::string_view bytes);

  Blocks blocks_;
  std::array<uint32_t, 8> state_;
  std::array<unsigned char, 64> pending_{};  // bytes of a block not yet whole
  size_t pending_size_ = 0;
  uint64_t length_ = 0;
};

// SHA-256 of `bytes` as 64 lower-case hex digits (with the CPU's SHA extensions where it has them).
std::string Sha256Hex(std::string_view bytes);

// The same from the portable rounds alone, which Sha256Hex uses on CPUs without the extensions
// (for tests that compare the two).
std::string Sha256HexPortable(std::string_view bytes);

}  // namespace mocap
