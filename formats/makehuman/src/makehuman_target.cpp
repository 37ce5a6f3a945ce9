// SPDX-License-Identifier: MIT
// MakeHuman .target morphs: "vertex dx dy dz" lines.
#include <charconv>
#include <cmath>
#include <string>

#include "mocap/base/file_io.h"
#include "mocap/base/number_text.h"
#include "mocap/formats/makehuman.h"

namespace mocap::formats {
namespace {

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

// The whitespace-separated fields of `line` with their 1-based columns.
size_t Fields(std::string_view line, std::string_view (&fields)[5], uint32_t (&columns)[5]) {
  size_t n = 0, i = 0;
  while (i < line.size() && n < 5) {
    while (i < line.size() && IsBlank(line[i])) ++i;
    const size_t b = i;
    while (i < line.size() && !IsBlank(line[i])) ++i;
    if (i > b) {
      fields[n] = line.substr(b, i - b);
      columns[n++] = static_cast<uint32_t>(b + 1);
    }
  }
  return n;
}

}  // namespace

ParseResult<MakeHumanTarget> ParseMakeHumanTarget(std::string_view text, std::string_view file, size_t vertex_count) {
  ParseResult<MakeHumanTarget> r;
  auto& d = r.diagnostics;
  MakeHumanTarget t;
  std::vector<uint8_t> seen(vertex_count, 0);
  uint32_t line_no = 0;
  for (size_t start = 0; start < text.size();) {
    const size_t end = std::min(text.find('\n', start), text.size());
    const std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++line_no;
    std::string_view fields[5];
    uint32_t columns[5] = {};
    const size_t n = Fields(line, fields, columns);
    if (n == 0 || fields[0][0] == '#') continue;
    if (n != 4) {
      d.Error(DiagCode::kMakeHumanTarget, SourceLocation::Text(file, line_no, n > 4 ? columns[4] : columns[0]),
              "expected 'vertex dx dy dz', found " + std::to_string(n) + " fields");
      return r;
    }
    uint64_t index = 0;
    const auto parsed = std::from_chars(fields[0].data(), fields[0].data() + fields[0].size(), index);
    if (parsed.ec != std::errc() || parsed.ptr != fields[0].data() + fields[0].size() || index >= vertex_count) {
      d.Error(DiagCode::kMakeHumanTarget, SourceLocation::Text(file, line_no, columns[0]),
              "vertex '" + std::string(fields[0]) + "' is not an index below " + std::to_string(vertex_count));
      return r;
    }
    const size_t v = static_cast<size_t>(index);
    if (seen[v]) {
      d.Error(DiagCode::kMakeHumanTarget, SourceLocation::Text(file, line_no, columns[0]), "vertex " + std::to_string(v) + " listed twice");
      return r;
    }
    seen[v] = 1;
    for (size_t c = 1; c < 4; ++c) {
      const std::optional<float> x = ParseDecimalFloat(fields[c]);
      if (!x || !std::isfinite(*x)) {
        d.Error(DiagCode::kMakeHumanTarget, SourceLocation::Text(file, line_no, columns[c]),
                "offset '" + std::string(fields[c]) + "' is not a finite number");
        return r;
      }
      t.offsets.push_back(*x);
    }
    t.vertices.push_back(static_cast<uint32_t>(v));
  }
  r.value = std::move(t);
  return r;
}

ParseResult<MakeHumanTarget> ReadMakeHumanTarget(const std::string& path, size_t vertex_count, uint64_t max_bytes) {
  ParseResult<MakeHumanTarget> r;
  const std::optional<std::string> text = ReadFileBytes(path, max_bytes, r.diagnostics);
  if (!text) return r;
  return ParseMakeHumanTarget(*text, path, vertex_count);
}

void ApplyMakeHumanTarget(const MakeHumanTarget& target, double weight, std::span<float> positions) {
  for (size_t i = 0; i < target.vertices.size(); ++i) {
    const size_t v = target.vertices[i];
    if (3 * v + 2 >= positions.size()) continue;  // a target of another mesh: ParseMakeHumanTarget checked the count
    for (size_t c = 0; c < 3; ++c) {
      positions[3 * v + c] = static_cast<float>(positions[3 * v + c] + weight * target.offsets[3 * i + c]);
    }
  }
}

}  // namespace mocap::formats
