// SPDX-License-Identifier: MIT
// Stanford PLY reader: the header, its counts against the data size, then the records through
// one of two cursors (ascii tokens, binary values) that share the element loop.
#include "mocap/formats/ply.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>

#include "mocap/base/file_io.h"
#include "mocap/base/number_text.h"

namespace mocap::formats {
namespace {

enum class PlyType : uint8_t { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

struct TypeInfo {
  PlyType type;
  size_t bytes;
  double lowest, highest;  // of the integer types (ascii values are checked against them)
};
constexpr TypeInfo kTypes[] = {
    {PlyType::kInt8, 1, -128.0, 127.0},
    {PlyType::kUint8, 1, 0.0, 255.0},
    {PlyType::kInt16, 2, -32768.0, 32767.0},
    {PlyType::kUint16, 2, 0.0, 65535.0},
    {PlyType::kInt32, 4, -2147483648.0, 2147483647.0},
    {PlyType::kUint32, 4, 0.0, 4294967295.0},
    {PlyType::kFloat32, 4, 0, 0},
    {PlyType::kFloat64, 8, 0, 0},
};
const TypeInfo& Info(PlyType t) { return kTypes[static_cast<size_t>(t)]; }
bool IsInteger(PlyType t) { return t < PlyType::kFloat32; }

// Both spellings of the specification (Turk's names and the sized ones).
std::optional<PlyType> TypeNamed(std::string_view name) {
  static constexpr std::pair<std::string_view, PlyType> kNames[] = {
      {"char", PlyType::kInt8},      {"int8", PlyType::kInt8},       {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},    {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16},  {"uint16", PlyType::kUint16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},    {"uint", PlyType::kUint32},     {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32},  {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  for (const auto& [n, t] : kNames) {
    if (n == name) return t;
  }
  return std::nullopt;
}

// What the element loop does with a property.
enum class Role : uint8_t { kSkip, kX, kY, kZ, kNx, kNy, kNz, kIndices };

struct Property {
  std::string name;
  PlyType type = PlyType::kFloat32;  // of the scalar, or of the list's items
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
  SourceLocation where;  // its name in the header
  Role role = Role::kSkip;
};

struct Element {
  std::string name;
  uint64_t count = 0;
  SourceLocation where, count_where;  // its name and its count in the header
  std::vector<Property> properties;
};

struct Header {
  PlyEncoding encoding = PlyEncoding::kAscii;
  std::vector<Element> elements;
  size_t data_offset = 0;  // the first byte after the end_header line
  uint32_t data_line = 0;  // its line (ascii)
  uint64_t vertex_count = 0;
};

struct Token {
  std::string_view text;
  uint32_t column;  // 1-based
};

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

void Tokenize(std::string_view line, std::vector<Token>& out) {
  out.clear();
  for (size_t i = 0; i < line.size();) {
    while (i < line.size() && IsSpace(line[i])) ++i;
    const size_t b = i;
    while (i < line.size() && !IsSpace(line[i])) ++i;
    if (i > b) out.push_back({line.substr(b, i - b), static_cast<uint32_t>(b + 1)});
  }
}

// The header, line by line: "ply", "format", "comment"/"obj_info", "element", "property",
// "end_header"; every error at its line and column.
class HeaderParser {
 public:
  HeaderParser(std::string_view file, const PlyReadOptions& options, Diagnostics& d)
      : file_(file), options_(options), d_(d) {}
  std::optional<Header> Parse(std::string_view bytes);

 private:
  bool Line(const std::vector<Token>& tok, uint32_t line_no);
  bool Format(const std::vector<Token>& tok, uint32_t line_no);
  bool NewElement(const std::vector<Token>& tok, uint32_t line_no);
  bool NewProperty(const std::vector<Token>& tok, uint32_t line_no);
  bool AssignRoles(uint32_t end_line);
  bool Fail(DiagCode code, uint32_t line, uint32_t column, std::string message) {
    d_.Error(code, SourceLocation::Text(file_, line, column), std::move(message));
    return false;
  }

  std::string_view file_;
  const PlyReadOptions& options_;
  Diagnostics& d_;
  Header h_;
  bool have_format_ = false, ended_ = false;
};

std::optional<Header> HeaderParser::Parse(std::string_view bytes) {
  std::vector<Token> tok;
  uint32_t line_no = 0;
  size_t pos = 0;
  while (!ended_) {
    const size_t eol = bytes.find('\n', pos);
    if (eol == std::string_view::npos) {
      Fail(DiagCode::kCacheFormat, line_no + 1, 1, "the header ends without 'end_header'");
      return std::nullopt;
    }
    Tokenize(bytes.substr(pos, eol - pos), tok);
    pos = eol + 1;
    ++line_no;
    if (line_no == 1) {
      if (tok.size() != 1 || tok[0].text != "ply") {
        Fail(DiagCode::kCacheFormat, 1, 1, "not a PLY file: the first line must be 'ply'");
        return std::nullopt;
      }
      continue;
    }
    if (!tok.empty() && !Line(tok, line_no)) return std::nullopt;
  }
  if (!AssignRoles(line_no)) return std::nullopt;
  h_.data_offset = pos;
  h_.data_line = line_no + 1;
  return std::move(h_);
}

bool HeaderParser::Line(const std::vector<Token>& tok, uint32_t line_no) {
  const std::string_view key = tok[0].text;
  if (key == "comment" || key == "obj_info") return true;
  if (key == "format") return Format(tok, line_no);
  if (key == "element") return NewElement(tok, line_no);
  if (key == "property") return NewProperty(tok, line_no);
  if (key == "end_header") {
    if (!have_format_) return Fail(DiagCode::kCacheFormat, line_no, 1, "no 'format' line before 'end_header'");
    ended_ = true;
    return true;
  }
  return Fail(DiagCode::kCacheFormat, line_no, 1, "unknown header keyword '" + std::string(key) + "'");
}

bool HeaderParser::Format(const std::vector<Token>& tok, uint32_t line_no) {
  if (have_format_) return Fail(DiagCode::kCacheFormat, line_no, 1, "a second 'format' line");
  if (tok.size() != 3) return Fail(DiagCode::kCacheFormat, line_no, 1, "expected 'format ENCODING 1.0'");
  const std::string_view encoding = tok[1].text;
  if (encoding == "ascii")
    h_.encoding = PlyEncoding::kAscii;
  else if (encoding == "binary_little_endian")
    h_.encoding = PlyEncoding::kBinaryLittleEndian;
  else if (encoding == "binary_big_endian")
    h_.encoding = PlyEncoding::kBinaryBigEndian;
  else
    return Fail(DiagCode::kUnsupported, line_no, tok[1].column, "unknown PLY encoding '" + std::string(encoding) + "'");
  if (tok[2].text != "1.0" && tok[2].text != "1")
    return Fail(DiagCode::kUnsupported, line_no, tok[2].column,
                "PLY version '" + std::string(tok[2].text) + "' (only 1.0 is read)");
  have_format_ = true;
  return true;
}

bool HeaderParser::NewElement(const std::vector<Token>& tok, uint32_t line_no) {
  if (tok.size() != 3) return Fail(DiagCode::kCacheFormat, line_no, 1, "expected 'element NAME COUNT'");
  Element e;
  e.name = std::string(tok[1].text);
  e.where = SourceLocation::Text(file_, line_no, tok[1].column);
  e.count_where = SourceLocation::Text(file_, line_no, tok[2].column);
  const std::string_view count = tok[2].text;
  const auto r = std::from_chars(count.data(), count.data() + count.size(), e.count);
  if (r.ec != std::errc() || r.ptr != count.data() + count.size())
    return Fail(DiagCode::kCacheFormat, line_no, tok[2].column, "bad element count '" + std::string(count) + "'");
  const uint64_t limit = e.name == "vertex" ? options_.max_vertices
                         : e.name == "face" ? options_.max_faces
                                            : UINT64_MAX;
  if (e.count > limit)
    return Fail(DiagCode::kLimitExceeded, line_no, tok[2].column,
                "header declares " + std::to_string(e.count) + " '" + e.name + "' records (limit " +
                    std::to_string(limit) + ")");
  for (const Element& other : h_.elements) {
    if (other.name == e.name)
      return Fail(DiagCode::kCacheFormat, line_no, tok[1].column, "a second element '" + e.name + "'");
  }
  if (e.name == "vertex") h_.vertex_count = e.count;
  h_.elements.push_back(std::move(e));
  return true;
}

bool HeaderParser::NewProperty(const std::vector<Token>& tok, uint32_t line_no) {
  if (h_.elements.empty()) return Fail(DiagCode::kCacheFormat, line_no, 1, "'property' before any 'element'");
  Property p;
  const bool is_list = tok.size() >= 2 && tok[1].text == "list";
  if (tok.size() != (is_list ? 5u : 3u))
    return Fail(DiagCode::kCacheFormat, line_no, 1,
                is_list ? "expected 'property list COUNT_TYPE TYPE NAME'" : "expected 'property TYPE NAME'");
  const size_t type_token = is_list ? 3 : 1;
  for (size_t k = is_list ? 2 : 1; k <= type_token; ++k) {
    const std::optional<PlyType> t = TypeNamed(tok[k].text);
    if (!t)
      return Fail(DiagCode::kCacheFormat, line_no, tok[k].column,
                  "unknown property type '" + std::string(tok[k].text) + "'");
    (k == type_token ? p.type : p.count_type) = *t;
  }
  if (is_list && !IsInteger(p.count_type))
    return Fail(DiagCode::kCacheFormat, line_no, tok[2].column, "a list count must have an integer type");
  p.is_list = is_list;
  p.name = std::string(tok.back().text);
  p.where = SourceLocation::Text(file_, line_no, tok.back().column);
  Element& e = h_.elements.back();
  for (const Property& other : e.properties) {
    if (other.name == p.name)
      return Fail(DiagCode::kCacheFormat, line_no, tok.back().column,
                  "a second property '" + p.name + "' in element '" + e.name + "'");
  }
  e.properties.push_back(std::move(p));
  return true;
}

// The vertex element's x y z (required) and nx ny nz (all three, else skipped); the face
// element's index list (required).
bool HeaderParser::AssignRoles(uint32_t end_line) {
  bool have_vertex = false;
  for (Element& e : h_.elements) {
    if (e.name == "vertex") {
      have_vertex = true;
      int normals = 0;
      static constexpr std::pair<std::string_view, Role> kRoles[] = {
          {"x", Role::kX}, {"y", Role::kY}, {"z", Role::kZ}, {"nx", Role::kNx}, {"ny", Role::kNy}, {"nz", Role::kNz}};
      for (const auto& [role_name, role] : kRoles) {
        const std::string_view name = role_name;  // (clang 14 lambdas cannot capture a structured binding)
        const auto p =
            std::find_if(e.properties.begin(), e.properties.end(), [&](const Property& q) { return q.name == name; });
        if (p == e.properties.end()) {
          if (role <= Role::kZ)
            return Fail(DiagCode::kCacheFormat, e.where.line, e.where.column,
                        "element 'vertex' has no property '" + std::string(name) + "'");
          continue;
        }
        if (p->is_list)
          return Fail(DiagCode::kCacheFormat, p->where.line, p->where.column,
                      "vertex property '" + p->name + "' is a list");
        p->role = role;
        normals += role >= Role::kNx;
      }
      if (normals != 3) {
        for (Property& p : e.properties) {
          if (p.role >= Role::kNx) p.role = Role::kSkip;
        }
      }
    } else if (e.name == "face") {
      const auto p = std::find_if(e.properties.begin(), e.properties.end(), [](const Property& q) {
        return q.name == "vertex_indices" || q.name == "vertex_index";
      });
      if (p == e.properties.end())
        return Fail(DiagCode::kCacheFormat, e.where.line, e.where.column,
                    "element 'face' has no list 'vertex_indices'");
      if (!p->is_list || !IsInteger(p->type))
        return Fail(DiagCode::kCacheFormat, p->where.line, p->where.column,
                    "'" + p->name + "' must be a list of integers");
      p->role = Role::kIndices;
    }
  }
  if (!have_vertex) return Fail(DiagCode::kCacheFormat, end_line, 1, "the header declares no element 'vertex'");
  return true;
}

// Every record needs at least its scalars' bytes and its lists' count bytes (binary), or one
// character and one separator per property (ascii): a count the data cannot hold is refused
// at the count, before anything is allocated.
bool CheckCounts(const Header& h, size_t data_bytes, Diagnostics& d) {
  const bool ascii = h.encoding == PlyEncoding::kAscii;
  uint64_t remaining = data_bytes + (ascii ? 1 : 0);  // the last ascii value needs no separator
  for (const Element& e : h.elements) {
    uint64_t record = 0;
    for (const Property& p : e.properties) record += ascii ? 2 : Info(p.is_list ? p.count_type : p.type).bytes;
    if (record == 0) continue;
    if (e.count > remaining / record) {
      d.Error(DiagCode::kCacheFormat, e.count_where,
              "header declares " + std::to_string(e.count) + " '" + e.name + "' records of at least " +
                  std::to_string(record) + " bytes each; the data after the header has " + std::to_string(data_bytes) +
                  " bytes");
      return false;
    }
    remaining -= e.count * record;
  }
  return true;
}

// Binary records in the file's byte order; values are located by their first byte.
class BinaryCursor {
 public:
  BinaryCursor(std::string_view bytes, size_t offset, bool big_endian, std::string_view file)
      : bytes_(bytes), pos_(offset), swap_(big_endian != (std::endian::native == std::endian::big)), file_(file) {}

  // The next value (every PLY type is exact as a double); false at the end of the data.
  bool Read(PlyType t, double& out) {
    last_ = pos_;
    const size_t n = Info(t).bytes;
    if (bytes_.size() - pos_ < n) return End();
    unsigned char b[8];
    std::memcpy(b, bytes_.data() + pos_, n);
    if (swap_) std::reverse(b, b + n);
    pos_ += n;
    out = Decode(t, b);
    return true;
  }
  bool Skip(PlyType t, uint64_t count) {
    last_ = pos_;
    if (count > (bytes_.size() - pos_) / Info(t).bytes) return End();
    pos_ += count * Info(t).bytes;
    return true;
  }
  SourceLocation Last() const { return SourceLocation::Byte(file_, last_); }
  const std::string& problem() const { return problem_; }
  // A warning when bytes follow the last record.
  void Finish(Diagnostics& d) const {
    if (pos_ < bytes_.size())
      d.Warning(DiagCode::kCacheFormat, SourceLocation::Byte(file_, pos_),
                std::to_string(bytes_.size() - pos_) + " bytes after the last record ignored");
  }

 private:
  bool End() {
    problem_ = "the data ends inside a record";
    last_ = bytes_.size();
    return false;
  }
  template <class T>
  static double As(const unsigned char* b) {
    T v;
    std::memcpy(&v, b, sizeof v);
    return static_cast<double>(v);
  }
  static double Decode(PlyType t, const unsigned char* b) {
    switch (t) {
      case PlyType::kInt8:
        return As<int8_t>(b);
      case PlyType::kUint8:
        return As<uint8_t>(b);
      case PlyType::kInt16:
        return As<int16_t>(b);
      case PlyType::kUint16:
        return As<uint16_t>(b);
      case PlyType::kInt32:
        return As<int32_t>(b);
      case PlyType::kUint32:
        return As<uint32_t>(b);
      case PlyType::kFloat32:
        return As<float>(b);
      case PlyType::kFloat64:
        return As<double>(b);
    }
    return 0;
  }

  std::string_view bytes_;
  size_t pos_, last_ = 0;
  bool swap_;
  std::string_view file_;
  std::string problem_;
};

// Ascii records: whitespace-separated values (a record need not be one line), located at
// line:column.
class AsciiCursor {
 public:
  AsciiCursor(std::string_view text, size_t offset, uint32_t line, std::string_view file)
      : text_(text), pos_(offset), line_(line), line_start_(offset), file_(file) {}

  bool Read(PlyType t, double& out) {
    const std::string_view token = Next();
    if (token.empty()) return End();
    if (IsInteger(t)) {
      int64_t v = 0;
      const auto r = std::from_chars(token.data(), token.data() + token.size(), v);
      if (r.ec != std::errc() || r.ptr != token.data() + token.size()) return Bad("expected an integer, found", token);
      out = static_cast<double>(v);
      if (out < Info(t).lowest || out > Info(t).highest) return Bad("integer out of its type's range:", token);
      return true;
    }
    if (t == PlyType::kFloat32) {  // rounded once, from the text
      const std::optional<float> v = ParseDecimalFloat(token);
      out = v ? *v : 0.0;
      return v || Bad("bad number", token);
    }
    const std::optional<double> v = ParseDecimal(token);
    out = v ? *v : 0.0;
    return v || Bad("bad number", token);
  }
  // Skipped values are checked against their type all the same (a file with a "1x" or a uchar
  // of 256 anywhere is broken, whichever property holds it).
  bool Skip(PlyType t, uint64_t count) {
    double ignored = 0;
    for (uint64_t k = 0; k < count; ++k) {
      if (!Read(t, ignored)) return false;
    }
    return true;
  }
  SourceLocation Last() const { return SourceLocation::Text(file_, last_line_, last_column_); }
  const std::string& problem() const { return problem_; }
  void Finish(Diagnostics& d) {
    if (!Next().empty()) d.Warning(DiagCode::kCacheFormat, Last(), "data after the last record ignored");
  }

 private:
  std::string_view Next() {
    while (pos_ < text_.size() && (IsSpace(text_[pos_]) || text_[pos_] == '\n')) {
      if (text_[pos_++] == '\n') ++line_, line_start_ = pos_;
    }
    const size_t b = pos_;
    while (pos_ < text_.size() && !IsSpace(text_[pos_]) && text_[pos_] != '\n') ++pos_;
    last_line_ = line_;
    last_column_ = static_cast<uint32_t>(b - line_start_ + 1);
    return text_.substr(b, pos_ - b);
  }
  bool End() {
    problem_ = "the data ends inside a record";
    return false;
  }
  bool Bad(const char* what, std::string_view token) {
    problem_ = std::string(what) + " '" + std::string(token) + "'";
    return false;
  }

  std::string_view text_;
  size_t pos_;
  uint32_t line_;
  size_t line_start_;
  uint32_t last_line_ = 0, last_column_ = 0;
  std::string_view file_;
  std::string problem_;
};

// The element loop over either cursor: positions, normals and triangles into `out`.
template <class Cursor>
class RecordReader {
 public:
  RecordReader(Cursor& cursor, const Header& h, const PlyReadOptions& options, PlyMesh& out, Diagnostics& d)
      : c_(cursor), h_(h), options_(options), out_(out), d_(d) {}

  bool Run() {
    for (const Element& e : h_.elements) {
      if (e.properties.empty()) continue;  // records of nothing: no bytes, no tokens
      if (e.name == "vertex") Allocate(e);
      for (record_ = 0; record_ < e.count; ++record_) {
        for (const Property& p : e.properties) {
          if (!(p.is_list ? List(e, p) : Scalar(e, p))) return false;
        }
      }
    }
    c_.Finish(d_);
    return true;
  }

 private:
  void Allocate(const Element& e) {
    out_.mesh.positions.assign(3 * e.count, 0.f);
    const bool normals =
        std::any_of(e.properties.begin(), e.properties.end(), [](const Property& p) { return p.role == Role::kNx; });
    if (normals) out_.mesh.normals.assign(3 * e.count, 0.f);
  }
  bool Fail(const Element& e, std::string message) {
    d_.Error(DiagCode::kCacheFormat, c_.Last(),
             message + " (element '" + e.name + "' record " + std::to_string(record_) + ")");
    return false;
  }
  bool CursorFailed(const Element& e) { return Fail(e, c_.problem()); }

  // A scalar with a role is one of the vertex element's coordinates.
  bool Scalar(const Element& e, const Property& p) {
    if (p.role == Role::kSkip) return c_.Skip(p.type, 1) || CursorFailed(e);
    double v = 0;
    if (!c_.Read(p.type, v)) return CursorFailed(e);
    if (!(std::abs(v) <= std::numeric_limits<float>::max()))  // also NaN; checked before the cast
      return Fail(e, "coordinate '" + p.name + "' is not a finite float");
    const auto f = static_cast<float>(v);
    const int axis = static_cast<int>(p.role) - static_cast<int>(p.role >= Role::kNx ? Role::kNx : Role::kX);
    (p.role >= Role::kNx ? out_.mesh.normals : out_.mesh.positions)[3 * record_ + static_cast<size_t>(axis)] = f;
    return true;
  }
  bool List(const Element& e, const Property& p) {
    double n = 0;
    if (!c_.Read(p.count_type, n)) return CursorFailed(e);
    if (n < 0) return Fail(e, "negative list count");
    const auto count = static_cast<uint64_t>(n);
    if (p.role != Role::kIndices) return c_.Skip(p.type, count) || CursorFailed(e);
    if (count < 3) return Fail(e, "face with fewer than 3 vertices");
    if (count > options_.max_face_corners) {
      d_.Error(DiagCode::kLimitExceeded, c_.Last(),
               "face with " + std::to_string(count) + " corners (at most " + std::to_string(options_.max_face_corners) +
                   " are read; triangulate the mesh first)");
      return false;
    }
    corners_.clear();
    for (uint64_t k = 0; k < count; ++k) {
      double v = 0;
      if (!c_.Read(p.type, v)) return CursorFailed(e);
      if (v < 0 || v >= static_cast<double>(h_.vertex_count))
        return Fail(e, "face index " + ShortestText(v) + " out of range (there are " + std::to_string(h_.vertex_count) +
                           " vertices)");
      corners_.push_back(static_cast<uint32_t>(v));
    }
    for (size_t k = 2; k < corners_.size(); ++k) {
      out_.mesh.triangles.insert(out_.mesh.triangles.end(), {corners_[0], corners_[k - 1], corners_[k]});
      out_.triangle_face.push_back(static_cast<uint32_t>(out_.polygon_count));
    }
    ++out_.polygon_count;
    return true;
  }

  Cursor& c_;
  const Header& h_;
  const PlyReadOptions& options_;
  PlyMesh& out_;
  Diagnostics& d_;
  uint64_t record_ = 0;
  std::vector<uint32_t> corners_;
};

}  // namespace

ParseResult<PlyMesh> ParsePly(std::string_view bytes, std::string_view file, const PlyReadOptions& options) {
  ParseResult<PlyMesh> r;
  const std::optional<Header> h = HeaderParser(file, options, r.diagnostics).Parse(bytes);
  if (!h || !CheckCounts(*h, bytes.size() - h->data_offset, r.diagnostics)) return r;
  PlyMesh m;
  m.encoding = h->encoding;
  bool ok = false;
  if (h->encoding == PlyEncoding::kAscii) {
    AsciiCursor cursor(bytes, h->data_offset, h->data_line, file);
    ok = RecordReader<AsciiCursor>(cursor, *h, options, m, r.diagnostics).Run();
  } else {
    BinaryCursor cursor(bytes, h->data_offset, h->encoding == PlyEncoding::kBinaryBigEndian, file);
    ok = RecordReader<BinaryCursor>(cursor, *h, options, m, r.diagnostics).Run();
  }
  if (ok) r.value = std::move(m);
  return r;
}

ParseResult<PlyMesh> ReadPly(const std::string& path, const PlyReadOptions& options) {
  ParseResult<PlyMesh> r;
  auto bytes = ReadFileBytes(path, options.max_bytes, r.diagnostics);
  if (!bytes) return r;
  return ParsePly(*bytes, path, options);
}

}  // namespace mocap::formats
