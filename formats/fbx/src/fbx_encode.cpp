// SPDX-License-Identifier: MIT
// Binary and ASCII encodings of the FBX node tree (fbx_node.h).
//
// Binary layout (the Blender Foundation's public notes on the format, 2013, and FBX 7.5's
// changes as Blender's reader describes them): a 27-byte header ("Kaydara FBX Binary  \0",
// 0x1A, 0x00, uint32 version), then node records. A record is: end offset (absolute), property
// count, property list length (uint32 each below 7500, uint64 from 7500 on), a uint8 name
// length and the name, the properties (a type code byte and the value; arrays as uint32 count,
// uint32 encoding 0 = raw / 1 = zlib, uint32 byte length, bytes), the child records and, when
// there are children (or no properties), a null record of 13 (25 from 7500) zero bytes. The
// top-level list ends with a null record too, then the footer.
#include <zlib.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cstring>

#include "fbx_node.h"
#include "mocap/base/number_text.h"

namespace mocap::formats::fbx {
namespace {

constexpr std::string_view kMagic{"Kaydara FBX Binary  \x00\x1a\x00", 23};
// The footer's fixed bytes, as Blender's exporter writes them (its notes find them unchanged in
// every file they studied); it pairs them with a fixed creation time and file id (fbx_scene.cpp).
constexpr std::array<uint8_t, 16> kFooterId = {0xfa, 0xbc, 0xab, 0x09, 0xd0, 0xc8, 0xd4, 0x66,
                                               0xb1, 0x76, 0xfb, 0x83, 0x1c, 0xf7, 0x26, 0x7e};
constexpr std::array<uint8_t, 16> kFooterMagic = {0xf8, 0x5a, 0x8c, 0x6a, 0xde, 0xf5, 0xd9, 0x7e,
                                                  0xec, 0xe9, 0x0c, 0xe3, 0x75, 0x8f, 0x29, 0x0b};
constexpr size_t kCompressAbove = 128;  // bytes; smaller arrays stay raw (Blender's exporter's rule)

bool Wide(uint32_t version) { return version >= 7500; }
uint64_t FieldBytes(uint32_t version) { return Wide(version) ? 8 : 4; }
uint64_t NullRecordBytes(uint32_t version) { return 3 * FieldBytes(version) + 1; }
bool IsArray(char type) { return type == 'f' || type == 'd' || type == 'l' || type == 'i' || type == 'b'; }

uint64_t ScalarBytes(char type) {
  switch (type) {
    case 'Y':
      return 2;
    case 'C':
      return 1;
    case 'I':
    case 'F':
      return 4;
    default:
      return 8;  // D L
  }
}

// Compresses an array property in place when that makes it smaller.
void Compress(Property& p) {
  if (p.compressed || p.bytes.size() <= kCompressAbove) return;
  uLongf size = compressBound(static_cast<uLong>(p.bytes.size()));
  std::string out(size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(out.data()), &size, reinterpret_cast<const Bytef*>(p.bytes.data()),
                static_cast<uLong>(p.bytes.size()), 1) != Z_OK ||
      size >= p.bytes.size()) {
    return;
  }
  out.resize(size);
  p.bytes = std::move(out);
  p.compressed = true;
}

uint64_t PropertyBytes(const Property& p) {
  if (IsArray(p.type)) return 1 + 12 + p.bytes.size();
  if (p.type == 'S' || p.type == 'R') return 1 + 4 + p.bytes.size();
  return 1 + ScalarBytes(p.type);
}

uint64_t PropertyListBytes(const Node& node) {
  uint64_t bytes = 0;
  for (const Property& p : node.properties) bytes += PropertyBytes(p);
  return bytes;
}

bool NeedsNullRecord(const Node& node) {
  return !node.children.empty() || node.properties.empty() || node.always_null_record;
}

// Sets encoded_size of `node` and its children (compressing arrays); false when an array or a
// name cannot be encoded at all.
bool Measure(Node& node, uint32_t version, std::string& error) {
  if (node.name.size() > 255) {
    error = "node name longer than 255 bytes: '" + node.name.substr(0, 40) + "...'";
    return false;
  }
  for (Property& p : node.properties) {
    if (!IsArray(p.type)) continue;
    Compress(p);
    if (p.bytes.size() > UINT32_MAX) {
      error = "array '" + node.name + "' of " + std::to_string(p.count) +
              " elements is larger than FBX's 4 GiB array limit";
      return false;
    }
  }
  uint64_t size = 3 * FieldBytes(version) + 1 + node.name.size() + PropertyListBytes(node);
  for (Node& child : node.children) {
    if (!Measure(child, version, error)) return false;
    size += child.encoded_size;
  }
  if (NeedsNullRecord(node)) size += NullRecordBytes(version);
  node.encoded_size = size;
  return true;
}

uint64_t FooterBytes(uint64_t end_of_nodes) {
  const uint64_t after_id = end_of_nodes + 16 + 4;
  const uint64_t pad = ((after_id + 15) & ~uint64_t{15}) - after_id;
  return 16 + 4 + (pad == 0 ? 16 : pad) + 4 + 120 + 16;
}

// Bytes to the sink through a buffer (few large writes instead of many small ones).
class Writer {
 public:
  explicit Writer(const Sink& sink) : sink_(sink) { buffer_.reserve(kFlushAt + 4096); }
  void Bytes(std::string_view bytes) {
    if (!ok_) return;
    if (bytes.size() >= kFlushAt) {
      Flush();
      ok_ = ok_ && sink_(bytes);
      return;
    }
    buffer_.append(bytes);
    if (buffer_.size() >= kFlushAt) Flush();
  }
  template <class T>
  void Le(T value) {  // little-endian, as every x86 and ARM machine this builds for stores it
    char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    Bytes(std::string_view(raw, sizeof(T)));
  }
  void Zeros(uint64_t n) {
    static const char kZeros[128] = {};
    while (n > 0) {
      const uint64_t k = n < sizeof kZeros ? n : sizeof kZeros;
      Bytes(std::string_view(kZeros, k));
      n -= k;
    }
  }
  bool Flush() {
    if (ok_ && !buffer_.empty()) ok_ = sink_(buffer_);
    buffer_.clear();
    return ok_;
  }
  bool ok() const { return ok_; }

 private:
  static constexpr size_t kFlushAt = 1 << 20;
  const Sink& sink_;
  std::string buffer_;
  bool ok_ = true;
};

void WriteProperty(const Property& p, Writer& w) {
  w.Bytes(std::string_view(&p.type, 1));
  if (IsArray(p.type)) {
    w.Le<uint32_t>(p.count);
    w.Le<uint32_t>(p.compressed ? 1 : 0);
    w.Le<uint32_t>(static_cast<uint32_t>(p.bytes.size()));
    w.Bytes(p.bytes);
    return;
  }
  switch (p.type) {
    case 'Y':
      return w.Le<int16_t>(static_cast<int16_t>(p.integer));
    case 'C':
      return w.Le<uint8_t>(p.integer ? 1 : 0);
    case 'I':
      return w.Le<int32_t>(static_cast<int32_t>(p.integer));
    case 'L':
      return w.Le<int64_t>(p.integer);
    case 'F':
      return w.Le<float>(static_cast<float>(p.real));
    case 'D':
      return w.Le<double>(p.real);
    default:  // S R
      w.Le<uint32_t>(static_cast<uint32_t>(p.bytes.size()));
      w.Bytes(p.bytes);
  }
}

void WriteField(uint64_t value, uint32_t version, Writer& w) {
  if (Wide(version)) {
    w.Le<uint64_t>(value);
  } else {
    w.Le<uint32_t>(static_cast<uint32_t>(value));
  }
}

// The record of `node` starting at `offset`; false when a field overflows the version's width.
bool WriteNode(const Node& node, uint64_t offset, uint32_t version, Writer& w, std::string& error) {
  const uint64_t end = offset + node.encoded_size;
  const uint64_t list_bytes = PropertyListBytes(node);
  if (!Wide(version) && (end > UINT32_MAX || list_bytes > UINT32_MAX)) {
    error = "FBX " + std::to_string(version) + " stores record offsets in 32 bits, but record '" + node.name +
            "' ends at byte " + std::to_string(end) + " (past 4 GiB); FBX 7500 has 64-bit offsets";
    return false;
  }
  WriteField(end, version, w);
  WriteField(node.properties.size(), version, w);
  WriteField(list_bytes, version, w);
  w.Le<uint8_t>(static_cast<uint8_t>(node.name.size()));
  w.Bytes(node.name);
  for (const Property& p : node.properties) WriteProperty(p, w);
  uint64_t child_offset = offset + 3 * FieldBytes(version) + 1 + node.name.size() + list_bytes;
  for (const Node& child : node.children) {
    if (!WriteNode(child, child_offset, version, w, error)) return false;
    child_offset += child.encoded_size;
  }
  if (NeedsNullRecord(node)) w.Zeros(NullRecordBytes(version));
  return w.ok();
}

void WriteFooter(uint64_t end_of_nodes, uint32_t version, Writer& w) {
  w.Bytes(std::string_view(reinterpret_cast<const char*>(kFooterId.data()), kFooterId.size()));
  w.Zeros(4);
  const uint64_t footer = FooterBytes(end_of_nodes);
  w.Zeros(footer - (16 + 4 + 4 + 120 + 16));  // pads the version below to a 16-byte boundary
  w.Le<uint32_t>(version);
  w.Zeros(120);
  w.Bytes(std::string_view(reinterpret_cast<const char*>(kFooterMagic.data()), kFooterMagic.size()));
}

}  // namespace

bool BinarySize(std::vector<Node>& top, uint32_t version, uint64_t& size, std::string& error, uint64_t base_offset) {
  uint64_t end = base_offset;
  for (Node& node : top) {
    if (!Measure(node, version, error)) return false;
    end += node.encoded_size;
  }
  end += NullRecordBytes(version);
  size = end + FooterBytes(end);
  return true;
}

uint64_t LastRecordEnd(const std::vector<Node>& top, uint64_t base_offset) {
  uint64_t end = base_offset;
  for (const Node& node : top) end += node.encoded_size;
  return end;
}

bool EncodeBinary(std::vector<Node>& top, uint32_t version, const Sink& sink, std::string& error,
                  uint64_t base_offset) {
  uint64_t size = 0;
  if (!BinarySize(top, version, size, error, base_offset)) return false;
  Writer w(sink);
  if (base_offset == 27) {
    w.Bytes(kMagic);
    w.Le<uint32_t>(version);
  }
  uint64_t offset = base_offset;
  for (const Node& node : top) {
    if (!WriteNode(node, offset, version, w, error)) return false;
    offset += node.encoded_size;
  }
  w.Zeros(NullRecordBytes(version));
  WriteFooter(offset + NullRecordBytes(version), version, w);
  return w.Flush();
}

// ---------------------------------------------------------------------------------------------
// ASCII

namespace {

// "Name\x00\x01Class" -> "Class::Name"; quotes become &quot; (ASCII FBX has no escapes).
std::string AsciiString(const std::string& bytes) {
  std::string text = bytes;
  if (const size_t sep = bytes.find(std::string_view("\x00\x01", 2)); sep != std::string::npos) {
    text = bytes.substr(sep + 2) + "::" + bytes.substr(0, sep);
  }
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') {
      out += "&quot;";
    } else {
      out.push_back(c);
    }
  }
  return out + "\"";
}

void AppendFloat(std::string& out, float value) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  out.append(buf, r.ptr);
}

template <class T>
T Element(const std::string& bytes, size_t i) {
  T v;
  std::memcpy(&v, bytes.data() + i * sizeof(T), sizeof(T));
  return v;
}

// The elements of an array property, comma-separated, 16 to a line.
void AppendArrayValues(const Property& p, const std::string& indent, std::string& out) {
  for (uint32_t i = 0; i < p.count; ++i) {
    if (i > 0) out += (i % 16 == 0) ? ",\n" + indent + "   " : ",";
    switch (p.type) {
      case 'f':
        AppendFloat(out, Element<float>(p.bytes, i));
        break;
      case 'd':
        AppendShortest(out, Element<double>(p.bytes, i));
        break;
      case 'l':
        out += std::to_string(Element<int64_t>(p.bytes, i));
        break;
      case 'i':
        out += std::to_string(Element<int32_t>(p.bytes, i));
        break;
      default:
        out += std::to_string(static_cast<int>(Element<uint8_t>(p.bytes, i)));
        break;
    }
  }
}

void AppendScalar(const Property& p, std::string& out) {
  switch (p.type) {
    case 'C':
      out += p.integer ? "T" : "F";
      break;
    case 'F':
      AppendFloat(out, static_cast<float>(p.real));
      break;
    case 'D':
      AppendShortest(out, p.real);
      break;
    case 'S':
    case 'R':
      out += AsciiString(p.bytes);
      break;
    default:
      out += std::to_string(p.integer);
      break;  // Y I L
  }
}

void AppendNode(const Node& node, size_t depth, std::string& out) {
  const std::string indent(depth, '\t');
  out += indent + node.name + ":";
  if (node.properties.size() == 1 && IsArray(node.properties[0].type)) {
    const Property& p = node.properties[0];
    out += " *" + std::to_string(p.count) + " {\n" + indent + "\ta: ";
    AppendArrayValues(p, indent + "\t", out);
    out += "\n" + indent + "}\n";
    return;
  }
  for (size_t i = 0; i < node.properties.size(); ++i) {
    out += i == 0 ? " " : ", ";
    AppendScalar(node.properties[i], out);
  }
  if (!NeedsNullRecord(node)) {
    out += "\n";
    return;
  }
  out += node.properties.empty() ? "  {\n" : " {\n";
  for (const Node& child : node.children) AppendNode(child, depth + 1, out);
  out += indent + "}\n";
}

}  // namespace

bool EncodeAscii(const std::vector<Node>& top, uint32_t version, const Sink& sink) {
  std::string out = "; FBX " + std::to_string(version / 1000) + "." + std::to_string(version / 100 % 10) + "." +
                    std::to_string(version % 100) + " project file\n; Created by mocapkit\n" +
                    "; ----------------------------------------------------\n\n";
  for (const Node& node : top) {
    AppendNode(node, 0, out);
    if (out.size() >= (1u << 20)) {
      if (!sink(out)) return false;
      out.clear();
    }
  }
  return sink(out);
}

// ---------------------------------------------------------------------------------------------
// Building

Node& Node::Child(std::string child_name) { return children.emplace_back(std::move(child_name)); }

namespace {

Node& AddScalar(Node& node, char type, int64_t integer, double real) {
  Property p;
  p.type = type;
  p.integer = integer;
  p.real = real;
  node.properties.push_back(std::move(p));
  return node;
}

template <class T>
Node& AddArray(Node& node, char type, std::span<const T> values) {
  Property p;
  p.type = type;
  p.count = static_cast<uint32_t>(values.size());
  p.bytes.assign(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
  node.properties.push_back(std::move(p));
  return node;
}

}  // namespace

Node& Node::Int16(int16_t v) { return AddScalar(*this, 'Y', v, 0); }
Node& Node::Bool(bool v) { return AddScalar(*this, 'C', v ? 1 : 0, 0); }
Node& Node::Int32(int32_t v) { return AddScalar(*this, 'I', v, 0); }
Node& Node::Int64(int64_t v) { return AddScalar(*this, 'L', v, 0); }
Node& Node::Float32(float v) { return AddScalar(*this, 'F', 0, v); }
Node& Node::Float64(double v) { return AddScalar(*this, 'D', 0, v); }
Node& Node::String(std::string_view v) {
  Property p;
  p.type = 'S';
  p.bytes = std::string(v);
  properties.push_back(std::move(p));
  return *this;
}
Node& Node::Raw(std::string_view v) {
  String(v);
  properties.back().type = 'R';
  return *this;
}
Node& Node::Float32s(std::span<const float> v) { return AddArray(*this, 'f', v); }
Node& Node::Float64s(std::span<const double> v) { return AddArray(*this, 'd', v); }
Node& Node::Int64s(std::span<const int64_t> v) { return AddArray(*this, 'l', v); }
Node& Node::Int32s(std::span<const int32_t> v) { return AddArray(*this, 'i', v); }

std::string NameClass(std::string_view name, std::string_view cls) {
  std::string out(name);
  std::replace(out.begin(), out.end(), '\0', '_');  // a NUL would end the name part early
  out.append("\x00\x01", 2);
  out.append(cls);
  return out;
}

Node& AddP(Node& properties70, std::string_view name, std::string_view type, std::string_view label,
           std::string_view flags) {
  return properties70.Child("P").String(name).String(type).String(label).String(flags);
}

}  // namespace mocap::formats::fbx
