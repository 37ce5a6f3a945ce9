// SPDX-License-Identifier: MIT
// The FBX document as a tree of node records, and its two encodings (private to mocap::fbx).
//
// An FBX file is a list of nodes; each node has a name, a tuple of typed properties and child
// nodes. Property type codes (the binary format's, also used here for the ASCII form):
//   Y int16, C bool, I int32, L int64, F float32, D float64, S string, R raw bytes,
//   f/d/l/i/b arrays of float32/float64/int64/int32/bool.
// Object names are stored as binary FBX writes them, "Name\x00\x01Class"; the ASCII encoder
// writes them as "Class::Name".
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace mocap::formats::fbx {

struct Property {
  char type = 'I';
  int64_t integer = 0;  // Y C I L
  double real = 0;      // F D
  // S R: the bytes. Arrays: the elements, little-endian; after CompressArrays, the zlib stream
  // when `compressed`.
  std::string bytes;
  uint32_t count = 0;  // arrays: element count
  bool compressed = false;
};

struct Node {
  std::string name;
  std::vector<Property> properties;
  std::vector<Node> children;
  uint64_t encoded_size = 0;  // bytes of the binary record (set by the binary encoder)
  // A null record even without children: Blender's exporter writes one after AnimationStack and
  // AnimationLayer records, noting that readers need it there.
  bool always_null_record = false;

  explicit Node(std::string node_name = {}) : name(std::move(node_name)) {}

  // A new child named `child_name` (the reference is valid until the next child is added).
  Node& Child(std::string child_name);
  Node& Int16(int16_t v);
  Node& Bool(bool v);
  Node& Int32(int32_t v);
  Node& Int64(int64_t v);
  Node& Float32(float v);
  Node& Float64(double v);
  Node& String(std::string_view v);
  Node& Raw(std::string_view v);
  Node& Float32s(std::span<const float> v);
  Node& Float64s(std::span<const double> v);
  Node& Int64s(std::span<const int64_t> v);
  Node& Int32s(std::span<const int32_t> v);
};

// "Name\x00\x01Class": an object's name as binary FBX stores it (NUL bytes in the name become '_').
std::string NameClass(std::string_view name, std::string_view cls);

// A property of a Properties70 block: P: "name", "type", "label", "flags", values... The values
// are added to the returned node.
Node& AddP(Node& properties70, std::string_view name, std::string_view type, std::string_view label,
           std::string_view flags);

// Receives the encoded bytes in order; false stops the encoding (a write failed).
using Sink = std::function<bool(std::string_view)>;

// The binary file: header (version 7400: 32-bit record fields and 13-byte null records; 7500 and
// later: 64-bit and 25-byte), the nodes, the null record closing the top level, and the footer.
// Arrays larger than 128 bytes are zlib-compressed first (in place). `base_offset` is where the
// first node starts (27, after the header; tests place it elsewhere to reach the 4 GiB limit).
// False with `error` when a record offset, count or length does not fit the version's fields
// (version 7400 and a file past 4 GiB), or when the sink fails (then `error` is empty).
bool EncodeBinary(std::vector<Node>& top, uint32_t version, const Sink& sink, std::string& error,
                  uint64_t base_offset = 27);
// The size EncodeBinary would write for `version` (compresses the arrays as it would); false
// with `error` when an array is too large for any version.
bool BinarySize(std::vector<Node>& top, uint32_t version, uint64_t& size, std::string& error,
                uint64_t base_offset = 27);
// The largest record end offset of a file laid out from `base_offset` (what must fit in 32 bits
// for version 7400). BinarySize must have run.
uint64_t LastRecordEnd(const std::vector<Node>& top, uint64_t base_offset = 27);

// The ASCII form ("; FBX 7.4.0 project file", then one node per line, children in braces).
bool EncodeAscii(const std::vector<Node>& top, uint32_t version, const Sink& sink);

}  // namespace mocap::formats::fbx
