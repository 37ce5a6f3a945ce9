// SPDX-License-Identifier: MIT
// A strict decoder of binary FBX written for the tests from the public description of the layout
// (the Blender Foundation's notes; FBX 7.5's 64-bit fields and 25-byte null records), not from
// the writer: every record's end offset must match what was read, nested lists must end in a
// null record of the version's size, arrays must inflate to count x element size, and the
// footer must follow the top-level null record. Structure errors are test failures.
#pragma once

#include <gtest/gtest.h>
#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace mocap::test {

struct FbxValue {
  char type = 0;
  int64_t integer = 0;
  double real = 0;
  std::string bytes;              // S, R
  std::vector<double> numbers;    // arrays, as doubles
  std::vector<int64_t> integers;  // integer arrays
};

struct FbxRecord {
  std::string name;
  std::vector<FbxValue> values;
  std::vector<FbxRecord> children;
  uint64_t end_offset = 0;

  const FbxRecord* Find(const std::string& child) const {
    for (const FbxRecord& c : children) {
      if (c.name == child) return &c;
    }
    return nullptr;
  }
  std::vector<const FbxRecord*> All(const std::string& child) const {
    std::vector<const FbxRecord*> out;
    for (const FbxRecord& c : children) {
      if (c.name == child) out.push_back(&c);
    }
    return out;
  }
};

struct FbxFile {
  uint32_t version = 0;
  std::vector<FbxRecord> top;
  uint64_t max_end_offset = 0;
  bool ok = false;
};

class FbxDecoder {
 public:
  explicit FbxDecoder(const std::string& bytes) : b_(bytes) {}

  FbxFile Decode() {
    FbxFile file;
    const std::string magic("Kaydara FBX Binary  \x00\x1a\x00", 23);
    if (b_.compare(0, magic.size(), magic) != 0) return Fail(file, "no Kaydara magic");
    pos_ = 23;
    file.version = static_cast<uint32_t>(Uint(4));
    wide_ = file.version >= 7500;
    while (ok_) {
      FbxRecord r;
      if (!Record(r)) break;
      file.top.push_back(std::move(r));
    }
    if (!ok_) return Fail(file, error_);
    file.max_end_offset = max_end_;
    if (!Footer(file.version)) return Fail(file, "bad footer at " + std::to_string(pos_));
    file.ok = true;
    return file;
  }

 private:
  FbxFile& Fail(FbxFile& f, const std::string& why) {
    ADD_FAILURE() << "FBX decode: " << why;
    return f;
  }
  bool Need(uint64_t n) {
    if (pos_ + n > b_.size()) {
      ok_ = false;
      error_ = "truncated at " + std::to_string(pos_);
    }
    return ok_;
  }
  uint64_t Uint(int bytes) {
    if (!Need(static_cast<uint64_t>(bytes))) return 0;
    uint64_t v = 0;
    for (int i = 0; i < bytes; ++i)
      v |= static_cast<uint64_t>(static_cast<uint8_t>(b_[pos_ + static_cast<uint64_t>(i)])) << (8 * i);
    pos_ += static_cast<uint64_t>(bytes);
    return v;
  }
  template <class T>
  T Raw() {
    T v{};
    if (!Need(sizeof(T))) return v;
    std::memcpy(&v, b_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  uint64_t Field() { return Uint(wide_ ? 8 : 4); }
  uint64_t NullBytes() const { return wide_ ? 25 : 13; }

  // false at a null record (or an error).
  bool Record(FbxRecord& r) {
    const uint64_t start = pos_;
    const uint64_t end = Field(), count = Field(), list = Field();
    const uint64_t name_length = Uint(1);
    if (!ok_) return false;
    if (end == 0) {
      if (count != 0 || list != 0 || name_length != 0) return Error("non-zero null record", start);
      return false;
    }
    if (!Need(name_length)) return false;
    r.name = b_.substr(pos_, name_length);
    pos_ += name_length;
    r.end_offset = end;
    max_end_ = std::max(max_end_, end);
    const uint64_t list_start = pos_;
    for (uint64_t i = 0; i < count && ok_; ++i) r.values.push_back(Value());
    if (ok_ && pos_ - list_start != list) return Error("property list length mismatch in " + r.name, start);
    if (ok_ && pos_ < end) {
      while (ok_ && pos_ < end - NullBytes()) {
        FbxRecord child;
        if (!Record(child)) return Error("early null record in " + r.name, pos_);
        r.children.push_back(std::move(child));
      }
      if (!Need(NullBytes())) return false;
      for (uint64_t i = 0; i < NullBytes(); ++i) {
        if (b_[pos_ + i] != 0) return Error("bad null record closing " + r.name, pos_);
      }
      pos_ += NullBytes();
    }
    if (ok_ && pos_ != end) return Error("end offset of " + r.name + " is " + std::to_string(end), pos_);
    return ok_;
  }
  bool Error(const std::string& why, uint64_t at) {
    if (ok_) error_ = why + " (byte " + std::to_string(at) + ")";
    ok_ = false;
    return false;
  }
  FbxValue Value() {
    FbxValue v;
    v.type = static_cast<char>(Uint(1));
    switch (v.type) {
      case 'Y':
        v.integer = Raw<int16_t>();
        break;
      case 'C':
        v.integer = Raw<uint8_t>();
        break;
      case 'I':
        v.integer = Raw<int32_t>();
        break;
      case 'L':
        v.integer = Raw<int64_t>();
        break;
      case 'F':
        v.real = Raw<float>();
        break;
      case 'D':
        v.real = Raw<double>();
        break;
      case 'S':
      case 'R': {
        const uint64_t n = Uint(4);
        if (Need(n)) v.bytes = b_.substr(pos_, n);
        pos_ += n;
        break;
      }
      case 'f':
      case 'd':
      case 'l':
      case 'i':
      case 'b':
        Array(v);
        break;
      default:
        Error(std::string("unknown property type '") + v.type + "'", pos_ - 1);
    }
    return v;
  }
  void Array(FbxValue& v) {
    const uint64_t count = Uint(4), encoding = Uint(4), length = Uint(4);
    if (!Need(length)) return;
    const size_t element = v.type == 'd' || v.type == 'l' ? 8 : v.type == 'b' ? 1 : 4;
    std::string data = b_.substr(pos_, length);
    pos_ += length;
    if (encoding == 1) {
      std::string out(count * element, '\0');
      uLongf size = static_cast<uLongf>(out.size());
      if (uncompress(reinterpret_cast<Bytef*>(out.data()), &size, reinterpret_cast<const Bytef*>(data.data()),
                     static_cast<uLong>(data.size())) != Z_OK ||
          size != out.size()) {
        Error("array does not inflate to its count", pos_);
        return;
      }
      data = std::move(out);
    } else if (encoding != 0 || data.size() != count * element) {
      Error("raw array length mismatch", pos_);
      return;
    }
    for (uint64_t i = 0; i < count; ++i) {
      const char* p = data.data() + i * element;
      double x = 0;
      int64_t n = 0;
      if (v.type == 'f') {
        float f;
        std::memcpy(&f, p, 4);
        x = f;
        n = static_cast<int64_t>(f);
      }
      if (v.type == 'd') {
        std::memcpy(&x, p, 8);
        n = static_cast<int64_t>(x);
      }
      if (v.type == 'i') {
        int32_t k;
        std::memcpy(&k, p, 4);
        n = k;
        x = static_cast<double>(k);
      }
      if (v.type == 'l') {
        std::memcpy(&n, p, 8);
        x = static_cast<double>(n);
      }
      if (v.type == 'b') {
        n = static_cast<uint8_t>(*p);
        x = static_cast<double>(n);
      }
      v.numbers.push_back(x);
      v.integers.push_back(n);
    }
  }
  // The footer: 16 id bytes, 4 zeros, padding to a 16-byte boundary (1..16 bytes), the version,
  // 120 zeros, 16 magic bytes, and nothing after.
  bool Footer(uint32_t version) {
    pos_ += 16 + 4;
    const uint64_t pad = ((pos_ + 15) & ~uint64_t{15}) - pos_;
    pos_ += pad == 0 ? 16 : pad;
    if (pos_ + 4 + 120 + 16 != b_.size()) return false;
    return Uint(4) == version;
  }

  const std::string& b_;
  uint64_t pos_ = 0;
  bool wide_ = false;
  bool ok_ = true;
  std::string error_;
  uint64_t max_end_ = 0;
};

inline FbxFile DecodeFbx(const std::string& bytes) { return FbxDecoder(bytes).Decode(); }

}  // namespace mocap::test
