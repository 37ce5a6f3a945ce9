// SPDX-License-Identifier: MIT
#include "asf_amc_text.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>

#include "mocap/base/number_text.h"

namespace mocap::formats::internal {

AcclaimLines::AcclaimLines(std::string_view text) : text_(text) {
  if (text_.size() >= 3 && static_cast<unsigned char>(text_[0]) == 0xEF &&
      static_cast<unsigned char>(text_[1]) == 0xBB && static_cast<unsigned char>(text_[2]) == 0xBF) {
    pos_ = 3;
    had_bom_ = true;
  }
}

bool AcclaimLines::Next(std::string_view& line) {
  if (pos_ >= text_.size()) return false;
  // memchr for '\n', then for a '\r' before it. The '\n' found is kept while it lies ahead: a
  // file of lone CR endings would otherwise be searched to its end for every line.
  const char* const data = text_.data();
  if (next_lf_ == std::string_view::npos || next_lf_ < pos_) {
    const void* lf = std::memchr(data + pos_, '\n', text_.size() - pos_);
    next_lf_ = lf ? static_cast<size_t>(static_cast<const char*>(lf) - data) : text_.size();
  }
  const void* cr = std::memchr(data + pos_, '\r', next_lf_ - pos_);
  const size_t end = cr ? static_cast<size_t>(static_cast<const char*>(cr) - data) : next_lf_;
  line = text_.substr(pos_, end - pos_);
  TakeLine(end - pos_);
  return true;
}

void AcclaimLines::TakeLine(size_t length) {
  size_t end = pos_ + length;
  line_offset_ = pos_;
  ++line_number_;
  if (end < text_.size()) {
    if (text_[end] == '\r' && end + 1 < text_.size() && text_[end + 1] == '\n') ++end;
    ++end;
  }
  pos_ = end;
}

namespace {
inline bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\f' || c == '\v'; }
}  // namespace

void SplitTokens(std::string_view line, std::vector<AcclaimToken>& out, bool split_parens) {
  out.clear();
  size_t i = 0;
  const size_t n = line.size();
  while (i < n) {
    while (i < n && IsBlank(line[i])) ++i;
    if (i >= n) break;
    if (split_parens && (line[i] == '(' || line[i] == ')')) {
      out.push_back({line.substr(i, 1), static_cast<uint32_t>(i + 1)});
      ++i;
      continue;
    }
    const size_t start = i;
    while (i < n && !IsBlank(line[i]) && !(split_parens && (line[i] == '(' || line[i] == ')'))) ++i;
    out.push_back({line.substr(start, i - start), static_cast<uint32_t>(start + 1)});
  }
}

char FirstNonBlank(std::string_view line) {
  for (char c : line) {
    if (!IsBlank(c)) return c;
  }
  return 0;
}

bool EqualsNoCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

std::string ToLower(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

std::optional<double> ParseDouble(std::string_view token) { return ParseDecimal(token); }

std::optional<int64_t> ParseInt(std::string_view token) {
  if (token.empty()) return std::nullopt;
  const char* first = token.data();
  const char* last = token.data() + token.size();
  if (*first == '+') ++first;
  int64_t value = 0;
  const auto result = std::from_chars(first, last, value);
  if (result.ec != std::errc() || result.ptr != last) return std::nullopt;
  return value;
}

void AppendDouble(std::string& out, double value) {
  if (std::isnan(value)) {
    out += "nan";
    return;
  }
  if (std::isinf(value)) {
    out += value > 0 ? "inf" : "-inf";
    return;
  }
  if (value == 0.0) value = 0.0;  // no "-0"
  AppendShortest(out, value);
}

std::string FormatDouble(double value) {
  std::string out;
  AppendDouble(out, value);
  return out;
}

double RoundSignificant(double value, int digits) {
  if (value == 0.0 || !std::isfinite(value)) return value;
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::scientific, digits - 1);
  if (result.ec != std::errc()) return value;
  const auto parsed = ParseDouble(std::string_view(buffer, static_cast<size_t>(result.ptr - buffer)));
  return parsed.value_or(value);
}

double RoundDecimals(double value, int decimals) {
  if (!std::isfinite(value) || std::abs(value) >= 1e15) return value;
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed, decimals);
  if (result.ec != std::errc()) return value;
  const double rounded = ParseDouble(std::string_view(buffer, static_cast<size_t>(result.ptr - buffer))).value_or(value);
  return rounded == 0.0 ? 0.0 : rounded;
}

}  // namespace mocap::formats::internal
