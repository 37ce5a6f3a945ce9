// SPDX-License-Identifier: MIT
#include "mocap/base/json_document.h"

#include <algorithm>
#include <string>

namespace mocap {
namespace {

// nlohmann-json's DOM builder, keeping where and why the parse stopped. Its SAX interface
// reports every error with the count of bytes read (the plain parse throws some, such as a
// number overflow, without a position).
class LocatingDomParser : public nlohmann::detail::json_sax_dom_parser<JsonDocument> {
 public:
  explicit LocatingDomParser(JsonDocument& document) : json_sax_dom_parser(document, /*allow_exceptions=*/false) {}
  bool parse_error(std::size_t bytes_read, const std::string& last_token, const nlohmann::detail::exception& error) {
    bytes_read_ = bytes_read;
    overflow_token_ = error.id == 406 ? last_token.size() : 0;  // out_of_range.406: a number too large
    reason_ = error.what();
    return false;
  }
  // 0-based: the byte where the parser stopped, or the first byte of a number too large.
  uint64_t offset() const {
    const uint64_t last = bytes_read_ > 0 ? bytes_read_ - 1 : 0;
    return overflow_token_ > 0 && overflow_token_ <= bytes_read_ ? bytes_read_ - overflow_token_ : last;
  }
  const std::string& reason() const { return reason_; }

 private:
  std::size_t bytes_read_ = 0;
  std::size_t overflow_token_ = 0;
  std::string reason_ = "JSON syntax error";
};

}  // namespace

std::optional<JsonDocument> ParseJsonObject(std::string_view text, std::string_view file_name, DiagCode code,
                                            Diagnostics& diagnostics) {
  JsonDocument doc;
  LocatingDomParser parser(doc);
  if (!JsonDocument::sax_parse(text.begin(), text.end(), &parser)) {
    const uint64_t offset = std::min<uint64_t>(parser.offset(), text.size());
    // The line and column of that byte too (1-based, the column in bytes), for text editors.
    const std::string_view before = text.substr(0, offset);
    const size_t line_start = before.rfind('\n');
    SourceLocation where = SourceLocation::Text(
        file_name, static_cast<uint32_t>(std::count(before.begin(), before.end(), '\n') + 1),
        static_cast<uint32_t>(offset - (line_start == std::string_view::npos ? 0 : line_start + 1) + 1));
    where.byte_offset = offset;
    where.has_byte_offset = true;
    diagnostics.Error(code, where, "JSON syntax error: " + parser.reason());
    return std::nullopt;
  }
  if (!doc.is_object()) {
    diagnostics.Error(code, SourceLocation::Json(file_name, ""), "the top level must be a JSON object");
    return std::nullopt;
  }
  return doc;
}

}  // namespace mocap
