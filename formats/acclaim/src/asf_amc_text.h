// SPDX-License-Identifier: MIT
// Private text helpers shared by the ASF and AMC readers and writers: a line/token scanner with
// 1-based line and column numbers, locale-independent number parsing and shortest printing.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/base/diagnostics.h"

namespace mocap::formats {
struct AsfDocument;
}  // namespace mocap::formats

namespace mocap::formats::internal {

struct AcclaimToken {
  std::string_view text;
  uint32_t column = 0;  // 1-based byte column
};

// Iterates over the lines of a text (LF, CRLF or CR endings); skips a leading UTF-8 BOM.
class AcclaimLines {
 public:
  explicit AcclaimLines(std::string_view text);
  // Next line (without its ending); false at the end of the text.
  bool Next(std::string_view& line);
  // For readers that find the next line's end themselves: the text from that line on, and
  // TakeLine(n) to consume the line as its first n bytes (where a line ending or the end is).
  std::string_view Rest() const { return text_.substr(pos_); }
  void TakeLine(size_t length);
  uint32_t line_number() const { return line_number_; }
  uint64_t line_offset() const { return line_offset_; }
  bool had_bom() const { return had_bom_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  size_t next_lf_ = std::string_view::npos;  // the first '\n' at or after pos_ (or the end); npos: not searched yet
  uint32_t line_number_ = 0;
  uint64_t line_offset_ = 0;
  bool had_bom_ = false;
};

// Splits a line at spaces/tabs (and, when `split_parens`, makes '(' and ')' separate tokens).
void SplitTokens(std::string_view line, std::vector<AcclaimToken>& out, bool split_parens = false);

// The first non-blank character of a line, or 0.
char FirstNonBlank(std::string_view line);

bool EqualsNoCase(std::string_view a, std::string_view b);
std::string ToLower(std::string_view s);

// Parses the whole token as a double (a leading '+' allowed; "inf", "-inf", "nan" accepted and
// returned as such: callers check finiteness). nullopt if the token is not entirely a number.
std::optional<double> ParseDouble(std::string_view token);
// Parses the whole token as a decimal integer (optional sign); nullopt on junk or overflow.
std::optional<int64_t> ParseInt(std::string_view token);

// Shortest decimal text that re-parses to exactly `value`; "inf", "-inf", "nan" otherwise.
std::string FormatDouble(double value);
void AppendDouble(std::string& out, double value);
// Rounds to `digits` significant decimal digits (keeps 0, inf, nan).
double RoundSignificant(double value, int digits);
// Rounds to `decimals` places after the point (values of 1e15 and more are returned as is).
double RoundDecimals(double value, int decimals);

// Index of the first of `items` (anything with a `name` member) called `name`.
template <typename Item>
std::optional<size_t> IndexOfName(const std::vector<Item>& items, std::string_view name) {
  for (size_t i = 0; i < items.size(); ++i) {
    if (items[i].name == name) return i;
  }
  return std::nullopt;
}

// Whether a bone of `asf` has a translation or length dof ('t', 'l'): its canonical translation
// then comes from the values and may overflow in one frame alone (asf_canonical.cpp).
bool HasBoneTranslation(const AsfDocument& asf);

// A location on a line for diagnostics.
inline SourceLocation AcclaimWhere(std::string_view file, uint32_t line, uint32_t column, uint64_t line_offset) {
  SourceLocation where = SourceLocation::Byte(file, line_offset + (column > 0 ? column - 1 : 0));
  where.line = line;
  where.column = column == 0 ? 1 : column;
  return where;
}

}  // namespace mocap::formats::internal
