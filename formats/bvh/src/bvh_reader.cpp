// SPDX-License-Identifier: MIT
// BVH reader: one pass over the whole buffer with a hand-written lexer. The hierarchy is parsed
// iteratively (an explicit block stack, no recursion); the motion section is a tight line-based
// loop over fast_float. Line and column are computed from the byte offset only when a
// diagnostic is made.
#include <fast_float/fast_float.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <exception>
#include <span>
#include <string>
#include <system_error>
#include <thread>
#include <unordered_map>

#include "bvh_internal.h"
#include "mocap/base/file_io.h"  // TextTrail
#include "mocap/base/huge_pages.h"
#include "mocap/base/number_text.h"
#include "mocap/base/progress.h"
#include "mocap/formats/bvh.h"
#include "mocap/skin/parallel_ranges.h"  // ResolveThreadCount

namespace mocap::formats {
namespace {

constexpr bool IsHSpace(char c) { return c == ' ' || c == '\t' || c == '\f' || c == '\v'; }
constexpr bool IsNewline(char c) { return c == '\n' || c == '\r'; }
constexpr bool IsSpace(char c) { return IsHSpace(c) || IsNewline(c); }
constexpr char Lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

// `lower` must be lower case.
bool EqualsNoCase(std::string_view s, std::string_view lower) {
  if (s.size() != lower.size()) return false;
  for (size_t i = 0; i < s.size(); ++i) {
    if (Lower(s[i]) != lower[i]) return false;
  }
  return true;
}

std::string Quoted(std::string_view s) {
  constexpr size_t kMax = 40;
  std::string out = "'";
  for (size_t i = 0; i < s.size() && i < kMax; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c >= 0x7f) {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  if (s.size() > kMax) out += "...";
  out += "'";
  return out;
}

bool IsValidUtf8(std::string_view s) {
  size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    size_t extra = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0 && c >= 0xC2) {
      extra = 1;
    } else if ((c & 0xF0) == 0xE0) {
      extra = 2;
    } else if ((c & 0xF8) == 0xF0 && c <= 0xF4) {
      extra = 3;
    } else {
      return false;
    }
    if (i + extra >= s.size()) return false;
    for (size_t k = 1; k <= extra; ++k) {
      if ((static_cast<unsigned char>(s[i + k]) & 0xC0) != 0x80) return false;
    }
    i += extra + 1;
  }
  return true;
}

// Backs a row buffer's reserved memory a window ahead of its end as rows are appended: one call
// per window instead of a page fault per 4 KiB page, and not all at once, so that the rows grow
// as the text behind the parse is given back (TextTrail) rather than beside all of it. A window
// of 2 MiB (a huge page): 4 MiB ones kept 3 MiB a share backed and unused, on average.
class RowBacking {
 public:
  void Ahead(std::vector<double>& v) {
    if (v.data() != data_) {  // a new buffer: backed as far as it is written
      data_ = v.data();
      backed_ = v.size();
    }
    if (v.size() + kWindow / 2 < backed_) return;
    const size_t to = std::min(v.capacity(), backed_ + kWindow);
    if (to > backed_) PopulateForWriting(data_ + backed_, (to - backed_) * sizeof(double));
    backed_ = std::max(backed_, to);
  }

 private:
  static constexpr size_t kWindow = kHugePageBytes / sizeof(double);
  double* data_ = nullptr;
  size_t backed_ = 0;
};

// Maps byte offsets to 1-based line:column. Forward queries continue from the last one, so a
// sequence of increasing offsets costs one pass over the text in total.
// Text given back (BvhParseOptions::text_read) is asked for first (text_needed); where it cannot
// be had, the location is the byte offset alone.
class LineLocator {
 public:
  LineLocator(std::string_view text, std::string_view file, const std::function<bool(size_t, size_t)>& needed)
      : text_(text), file_(file), needed_(needed) {}

  SourceLocation At(size_t offset) {
    offset = std::min(offset, text_.size());
    if (offset < cached_offset_) {
      cached_offset_ = 0;
      line_ = 1;
      line_start_ = 0;
    }
    if (needed_ && !needed_(cached_offset_, offset + 1)) return SourceLocation::Byte(file_, offset);
    for (size_t i = cached_offset_; i < offset; ++i) {
      const char c = text_[i];
      if (c == '\n' || (c == '\r' && (i + 1 >= text_.size() || text_[i + 1] != '\n'))) {
        ++line_;
        line_start_ = i + 1;
      }
    }
    cached_offset_ = offset;
    SourceLocation where = SourceLocation::Byte(file_, offset);
    where.line = line_;
    where.column = static_cast<uint32_t>(offset - line_start_ + 1);
    return where;
  }

 private:
  std::string_view text_;
  std::string_view file_;
  const std::function<bool(size_t, size_t)>& needed_;
  size_t cached_offset_ = 0;
  uint32_t line_ = 1;
  size_t line_start_ = 0;
};

enum class IntStatus { kOk, kLeadingZero, kBad, kOverflow };

// Strict non-negative decimal integer: digits only (no sign, fraction, exponent or hex).
IntStatus ParseStrictInt(std::string_view s, uint64_t& value) {
  value = 0;
  if (s.empty()) return IntStatus::kBad;
  for (char c : s) {
    if (c < '0' || c > '9') return IntStatus::kBad;
  }
  for (char c : s) {
    const uint64_t digit = static_cast<uint64_t>(c - '0');
    if (value > (UINT64_MAX - digit) / 10) return IntStatus::kOverflow;
    value = value * 10 + digit;
  }
  return (s.size() > 1 && s[0] == '0') ? IntStatus::kLeadingZero : IntStatus::kOk;
}

// Parses a whole token as a double; a leading '+' is accepted. False on any leftover character.
bool ParseDoubleToken(std::string_view s, double& value) {
  const char* first = s.data();
  const char* last = s.data() + s.size();
  if (first != last && *first == '+' && last - first > 1 && (first[1] == '.' || (first[1] >= '0' && first[1] <= '9'))) {
    ++first;
  }
  const auto result = fast_float::from_chars(first, last, value);
  return result.ec == std::errc() && result.ptr == last;
}

enum class Keyword { kOther, kRoot, kJoint, kEnd, kOffset, kChannels, kOpen, kClose, kMotion, kHierarchy };

Keyword Classify(std::string_view t) {
  if (t.size() == 1) {
    if (t[0] == '{') return Keyword::kOpen;
    if (t[0] == '}') return Keyword::kClose;
  }
  switch (t.size()) {
    case 3: return EqualsNoCase(t, "end") ? Keyword::kEnd : Keyword::kOther;
    case 4: return EqualsNoCase(t, "root") ? Keyword::kRoot : Keyword::kOther;
    case 5: return EqualsNoCase(t, "joint") ? Keyword::kJoint : Keyword::kOther;
    case 6:
      if (EqualsNoCase(t, "offset")) return Keyword::kOffset;
      return EqualsNoCase(t, "motion") ? Keyword::kMotion : Keyword::kOther;
    case 8: return EqualsNoCase(t, "channels") ? Keyword::kChannels : Keyword::kOther;
    case 9: return EqualsNoCase(t, "hierarchy") ? Keyword::kHierarchy : Keyword::kOther;
    default: return Keyword::kOther;
  }
}

// ReadCleanValue's general part (fast_float), out of line.
[[gnu::noinline]] const char* ReadCleanValueGeneral(const char* p, const char* end, double& out) {
  const auto result = fast_float::from_chars(p, end, out);
  if (result.ec != std::errc() || (result.ptr < end && !IsSpace(*result.ptr)) || !std::isfinite(out)) return nullptr;
  return result.ptr;
}

// One motion value that draws no diagnostic (the plain-decimal path, then fast_float; finite,
// followed by whitespace or the end), else null: the first step of Parser::ReadValue, and what
// ReadCleanRows reads. The plain path is inlined into the row loops and the general one kept
// out of line: as one function called per value, CMU 01_01's rows took 1.60 ms on one thread
// (1.42 now).
[[gnu::always_inline]] inline const char* ReadCleanValue(const char* p, const char* end, double& out) {
  if (const char* q = ParsePlainDecimal(p, end, out); q && (q == end || IsSpace(*q))) return q;
  return ReadCleanValueGeneral(p, end, out);
}

// The motion rows starting in [p, chunk_end) as ParseRows reads them when they draw no
// diagnostic: `cc` values apart by horizontal space, each row ending at a line break or at
// `end`, blank lines skipped. Hands each to on_row(values) and returns where reading stopped: the
// first row start at or past chunk_end, or the start of the first row that is anything else (a
// short, long or cut row, a bad or '+' number, a second HIERARCHY), left for ParseRows and its
// messages. No diagnostics: safe on several threads at once. on_read(bytes) is told of the bytes
// read every 16 KiB or so, for progress.
template <class OnRow, class OnRead>
const char* ReadCleanRows(const char* p, const char* chunk_end, const char* end, uint32_t cc, OnRow&& on_row,
                          OnRead&& on_read) {
  std::vector<double> row(cc);
  const char* reported = p;
  for (;;) {
    while (p < end && IsSpace(*p)) ++p;
    if (p >= chunk_end || p >= end) break;
    const char* q = p;
    for (uint32_t k = 0; k < cc; ++k) {
      if (k > 0) {
        const char* before = q;
        while (q < end && IsHSpace(*q)) ++q;
        if (q == before || q >= end || IsNewline(*q)) return p;
      }
      q = ReadCleanValue(q, end, row[k]);
      if (!q) return p;
    }
    while (q < end && IsHSpace(*q)) ++q;
    if (q < end && !IsNewline(*q)) return p;
    on_row(std::span<const double>(row));
    p = q;
    if (p - reported >= (ptrdiff_t{1} << 14)) {
      on_read(static_cast<size_t>(p - reported));
      reported = p;
    }
  }
  on_read(static_cast<size_t>(p - reported));
  return p;
}

// Below this many bytes of rows a file is read on one thread (a worker costs more to start).
constexpr size_t kParallelRowBytes = size_t{256} << 10;
// A lazy parse reads each worker's rows in windows of this many bytes: within a core's L2.
constexpr size_t kLazyWindowBytes = size_t{1} << 20;

class Parser {
 public:
  Parser(std::string_view text, std::string_view file, const BvhParseOptions& options, Diagnostics& diagnostics)
      : text_(text),
        file_(file),
        options_(options),
        diag_(diagnostics),
        locator_(text, file, options_.text_needed),
        lazy_(options.text_loaded_end < text.size() && options.text_needed),
        head_(lazy_ ? options.text_loaded_end : text.size()) {}

  std::optional<BvhDocument> Run();
  // A lazy parse (BvhParseOptions::text_loaded_end) that could not go on as a parse of the whole
  // text would: its result is not the document's.
  bool incomplete() const { return incomplete_; }

 private:
  struct Token {
    size_t begin = 0;
    size_t end = 0;
    bool newline_before = false;
    bool eof = false;
    std::string_view text;
  };
  struct Block {
    int32_t joint = -1;
    bool end_site = false;
    bool has_offset = false;
    bool has_channels = false;
    bool has_children = false;
  };

  void Error(DiagCode code, size_t offset, std::string message) {
    if (!failed_) diag_.Error(code, locator_.At(offset), std::move(message));
    failed_ = true;
  }
  // Warnings and notes are capped so that they can never crowd an error out of Diagnostics.
  void Warning(DiagCode code, size_t offset, std::string message) {
    if (Budget()) diag_.Warning(code, locator_.At(offset), std::move(message));
  }
  void Note(DiagCode code, const SourceLocation& where, std::string message) {
    if (Budget()) diag_.Note(code, where, std::move(message));
  }
  bool Budget() {
    constexpr uint32_t kMaxReports = 48;
    if (reports_ < kMaxReports) {
      ++reports_;
      return true;
    }
    if (reports_ == kMaxReports) {
      ++reports_;
      diag_.Note(DiagCode::kLimitExceeded, SourceLocation::File(file_), "further warnings and notes suppressed");
    }
    return false;
  }
  std::string JointLabel(int32_t joint) const { return "joint " + Quoted(doc_.joints[static_cast<size_t>(joint)].name); }

  Token Next();
  Token Peek() {
    const size_t saved = pos_;
    const Token t = Next();
    pos_ = saved;
    return t;
  }
  bool CheckEncoding();
  bool ParseHierarchy();
  // What one hierarchy keyword led to: carry on, the MOTION keyword (done), or an error.
  enum class Step { kNext, kMotion, kFailed };
  Step TopLevelItem(const Token& t, Keyword kw, std::vector<Block>& stack);
  Step EndSiteItem(const Token& t, Keyword kw, std::vector<Block>& stack);
  Step JointItem(const Token& t, Keyword kw, std::vector<Block>& stack);
  void ReportHierarchyEof(const Token& t, const std::vector<Block>& stack);
  bool CheckJointSection(const Token& t, const Block& block, bool seen, const char* section);
  bool OpenEndSite(const Token& end, std::vector<Block>& stack);
  bool OpenJoint(const Token& keyword, bool root, std::vector<Block>& stack);
  bool ReadJointName(const Token& keyword, bool root, Token& first, std::string& name);
  // The next token into `t`; at the end of the file an error "end of file <place><owner>".
  bool NextInside(Token& t, const char* place, const std::string& owner);
  bool ReadOffset(std::array<double, 3>& offset, const std::string& owner);
  bool ReadChannels(const Token& keyword, BvhDocument::Joint& joint);
  bool ExpectLabel(std::string_view first_word, std::string_view second_word, const char* label);
  Token ReadValueToken();
  bool ParseMotion();
  bool ParseFrameCount(Token& frames_token, uint64_t& declared);
  bool ParseFrameTime();
  bool ParseNoChannelMotion(const Token& frames_token, uint64_t declared, const char* p);
  bool ParseRows(const Token& frames_token, uint64_t declared, const char* p);
  // A lazy parse: reads in [begin, end) (text_needed) and, with `scan`, looks for NUL bytes in it,
  // which only a parse of the whole text reports as it must; false (incomplete) for either. True
  // otherwise. The rows' windows are not scanned: the clean row reader stops at any NUL byte, and
  // the serial loop that reads on from there reads in the rest of the text, scanned.
  bool Need(size_t begin, size_t end, bool scan);
  // The start of the line after the first line break at or after `from`, else the end; null for
  // an incomplete lazy parse.
  const char* LineAfter(const char* from);
  const char* ReadRowsInParallel(const char* p, int threads, bool first_only, uint64_t& rows, ProgressStage& progress);
  // How reading one motion row ended: complete, the last row cut short (dropped), or an error.
  enum class RowEnd { kComplete, kDropped, kFailed };
  RowEnd ReadRow(const char*& p, uint64_t row, double* out);
  RowEnd ReadValue(const char*& p, const char* row_start, uint64_t row, double& out);
  void ReportExtraValues(const char* p, uint64_t row);

  std::string_view text_;
  std::string_view file_;
  const BvhParseOptions& options_;
  Diagnostics& diag_;
  LineLocator locator_;
  size_t pos_ = 0;
  size_t last_comment_ = SIZE_MAX;
  bool failed_ = false;
  uint32_t reports_ = 0;
  BvhDocument doc_;
  std::unordered_map<std::string, int32_t> names_;
  const bool lazy_;
  const size_t head_;           // the text in memory from the start: all of it unless lazy
  size_t high_water_ = 0;       // the header's tokens were read from the text before this
  std::atomic<bool> incomplete_{false};
};

bool Parser::Need(size_t begin, size_t end, bool scan) {
  if (!lazy_) return true;
  end = std::min(end, text_.size());
  if (begin >= end || incomplete_) return !incomplete_;
  if (!options_.text_needed(begin, end) || (scan && std::memchr(text_.data() + begin, 0, end - begin))) incomplete_ = true;
  return !incomplete_;
}

const char* Parser::LineAfter(const char* from) {
  const char* const end = text_.data() + text_.size();
  if (!lazy_) {
    const void* newline = std::memchr(from, '\n', static_cast<size_t>(end - from));
    return newline ? static_cast<const char*>(newline) + 1 : end;
  }
  // Read in a span at a time, each twice the one before; a CR ends a line too, so that a file of
  // CR line ends is not read in whole here (its shares start after either).
  for (size_t span = size_t{64} << 10, at = 0;; span *= 2) {
    const size_t to = std::min(static_cast<size_t>(end - from), at + span);
    if (!Need(static_cast<size_t>(from + at - text_.data()), static_cast<size_t>(from + to - text_.data()), false)) return nullptr;
    const char* const lf = static_cast<const char*>(std::memchr(from + at, '\n', to - at));
    const char* const cr = static_cast<const char*>(std::memchr(from + at, '\r', static_cast<size_t>((lf ? lf : from + to) - (from + at))));
    if (cr || lf) return (cr ? cr : lf) + 1;
    if (from + to == end) return end;
    at = to;
  }
}

bool Parser::CheckEncoding() {
  if (text_.size() > options_.limits.max_bytes) {
    Error(DiagCode::kLimitExceeded, 0,
          "input is " + std::to_string(text_.size()) + " bytes, over the limit of " +
              std::to_string(options_.limits.max_bytes));
    return false;
  }
  if (lazy_ && head_ < 3) {  // the checks below read the first bytes
    incomplete_ = true;
    return false;
  }
  if (text_.size() >= 2 && ((text_[0] == '\xFF' && text_[1] == '\xFE') || (text_[0] == '\xFE' && text_[1] == '\xFF'))) {
    Error(DiagCode::kBvhBadEncoding, 0, "UTF-16 text is not supported; convert the file to UTF-8 or ASCII");
    return false;
  }
  // A lazy parse reads in the end first (its NUL padding is looked for from there): padding that
  // reaches back past it is left to a parse of the whole text.
  constexpr size_t kTailBytes = size_t{64} << 10;
  const size_t tail = lazy_ ? std::max(head_, text_.size() - std::min(text_.size(), kTailBytes)) : text_.size();
  if (lazy_ && !options_.text_needed(tail, text_.size())) {
    incomplete_ = true;
    return false;
  }
  // Lazily, not past what is read in: the end read first, or the head where the two meet.
  const size_t floor = lazy_ && tail > head_ ? tail : 0;
  size_t n = text_.size();
  while (n > floor && text_[n - 1] == '\0') --n;
  if (lazy_ && n <= tail && tail > head_) {
    incomplete_ = true;
    return false;
  }
  if (n < text_.size()) {
    Warning(DiagCode::kBvhBadEncoding, n, "NUL padding at the end of the file ignored");
    text_ = text_.substr(0, n);
  }
  // The first NUL of the text without its end's padding: the caller's, when it found it as it
  // read the bytes (a scan of a 33 MB text from memory is 4 ms on one core), else found here.
  // A lazy parse looks in the head and the end here, and in the rest as it reads it in (Need).
  if (lazy_) {
    if (std::memchr(text_.data(), 0, std::min(head_, n)) || (tail < n && std::memchr(text_.data() + tail, 0, n - tail))) {
      incomplete_ = true;
      return false;
    }
  }
  const void* found = lazy_ || options_.text_first_nul ? nullptr : std::memchr(text_.data(), 0, text_.size());
  const size_t nul = lazy_                    ? text_.size()
                     : options_.text_first_nul ? *options_.text_first_nul
                     : found                 ? static_cast<size_t>(static_cast<const char*>(found) - text_.data())
                                             : text_.size();
  if (nul < text_.size()) {
    Error(DiagCode::kBvhBadEncoding, nul, "NUL byte in text; the file is binary or UTF-16");
    return false;
  }
  if (text_.size() >= 3 && text_.substr(0, 3) == "\xEF\xBB\xBF") {
    Warning(DiagCode::kBvhBadEncoding, 0, "UTF-8 byte order mark ignored");
    pos_ = 3;
  }
  return true;
}

Parser::Token Parser::Next() {
  Token t;
  const size_t n = text_.size();
  while (pos_ < n) {
    const char c = text_[pos_];
    if (IsHSpace(c)) {
      ++pos_;
    } else if (IsNewline(c)) {
      t.newline_before = true;
      ++pos_;
    } else if (c == '#' || (c == '/' && pos_ + 1 < n && text_[pos_ + 1] == '/')) {
      if (last_comment_ == SIZE_MAX || pos_ > last_comment_) {
        last_comment_ = pos_;
        Warning(DiagCode::kBvhComment, pos_, "comment ignored (not part of BVH)");
      }
      while (pos_ < n && !IsNewline(text_[pos_])) ++pos_;
    } else {
      break;
    }
  }
  t.begin = pos_;
  if (pos_ >= n) {
    t.eof = true;
    t.end = pos_;
    high_water_ = std::max(high_water_, pos_ + 1);
    return t;
  }
  if (text_[pos_] == '{' || text_[pos_] == '}') {
    ++pos_;
  } else {
    while (pos_ < n && !IsSpace(text_[pos_]) && text_[pos_] != '{' && text_[pos_] != '}') ++pos_;
  }
  t.end = pos_;
  t.text = text_.substr(t.begin, t.end - t.begin);
  high_water_ = std::max(high_water_, pos_ + 1);
  if (t.text.size() > options_.limits.max_token_bytes) {
    Error(DiagCode::kLimitExceeded, t.begin,
          "token of " + std::to_string(t.text.size()) + " bytes exceeds the limit of " +
              std::to_string(options_.limits.max_token_bytes));
    t.eof = true;
  }
  return t;
}

bool Parser::NextInside(Token& t, const char* place, const std::string& owner) {
  t = Next();
  if (failed_) return false;
  if (t.eof) {
    Error(DiagCode::kBvhUnexpectedEof, t.begin, std::string("end of file ") + place + owner);
    return false;
  }
  return true;
}

bool Parser::ReadOffset(std::array<double, 3>& offset, const std::string& owner) {
  for (int k = 0; k < 3; ++k) {
    Token t;
    if (!NextInside(t, "in the OFFSET of ", owner)) return false;
    double v = 0;
    if (!ParseDoubleToken(t.text, v)) {
      Error(DiagCode::kBvhBadNumber, t.begin,
            "expected 3 OFFSET values for " + owner + ", found " + std::to_string(k) + " then " + Quoted(t.text));
      return false;
    }
    if (!std::isfinite(v)) {
      Error(DiagCode::kBvhNonFinite, t.begin, "non-finite OFFSET value " + Quoted(t.text) + " for " + owner);
      return false;
    }
    if (std::abs(v) > 1e15) {
      Warning(DiagCode::kBvhExtremeValue, t.begin, "OFFSET value " + Quoted(t.text) + " of " + owner + " is extreme");
    }
    offset[static_cast<size_t>(k)] = v;
  }
  const Token extra = Peek();
  if (!extra.eof && !extra.newline_before) {
    double v = 0;
    if (ParseDoubleToken(extra.text, v)) {
      Error(DiagCode::kBvhUnexpectedToken, extra.begin, "more than 3 OFFSET values for " + owner);
      return false;
    }
  }
  return true;
}

bool Parser::ReadChannels(const Token& keyword, BvhDocument::Joint& joint) {
  const std::string owner = "joint " + Quoted(joint.name);
  Token count_token;
  if (!NextInside(count_token, "after CHANNELS of ", owner)) return false;
  uint64_t count = 0;
  const IntStatus status = ParseStrictInt(count_token.text, count);
  if (status == IntStatus::kBad) {
    Error(DiagCode::kBvhBadInteger, count_token.begin,
          "expected a channel count (digits only) after CHANNELS of " + owner + ", found " + Quoted(count_token.text));
    return false;
  }
  if (status == IntStatus::kOverflow || count > 6) {
    Error(DiagCode::kBvhBadChannelCount, count_token.begin,
          "CHANNELS " + std::string(count_token.text.substr(0, 24)) + " of " + owner + " is out of range 0..6");
    return false;
  }
  if (status == IntStatus::kLeadingZero) {
    Warning(DiagCode::kBvhBadInteger, count_token.begin, "leading zeros in channel count " + Quoted(count_token.text));
  }
  uint8_t seen = 0;
  joint.channels.reserve(count);
  for (uint64_t k = 0; k < count; ++k) {
    Token t;
    if (!NextInside(t, "in the CHANNELS of ", owner)) return false;
    const std::optional<BvhChannel> channel = BvhChannelFromName(t.text);
    if (!channel) {
      if (Classify(t.text) != Keyword::kOther) {
        Error(DiagCode::kBvhBadChannelCount, count_token.begin,
              "CHANNELS " + std::to_string(count) + " of " + owner + " lists only " + std::to_string(k) +
                  " channel names");
      } else {
        Error(DiagCode::kBvhBadChannel, t.begin, "unknown channel " + Quoted(t.text) + " in " + owner);
      }
      return false;
    }
    const uint8_t bit = static_cast<uint8_t>(1u << static_cast<unsigned>(*channel));
    if (seen & bit) {
      Error(DiagCode::kBvhBadChannel, t.begin, "duplicate channel " + Quoted(t.text) + " in " + owner);
      return false;
    }
    seen |= bit;
    joint.channels.push_back(*channel);
  }
  const Token extra = Peek();
  if (!extra.eof && !extra.newline_before && BvhChannelFromName(extra.text)) {
    Error(DiagCode::kBvhBadChannelCount, extra.begin,
          "CHANNELS " + std::to_string(count) + " of " + owner + " lists more channel names than declared");
    return false;
  }
  const int positions = ((seen & 1) ? 1 : 0) + ((seen & 2) ? 1 : 0) + ((seen & 4) ? 1 : 0);
  if (positions == 1 || positions == 2) {
    Warning(DiagCode::kBvhPartialPosition, keyword.begin,
            owner + " has only " + std::to_string(positions) + " position channel(s); the missing axes count as 0");
  }
  joint.first_channel = doc_.channel_count;
  doc_.channel_count += static_cast<uint32_t>(count);
  return true;
}

bool Parser::OpenJoint(const Token& keyword, bool root, std::vector<Block>& stack) {
  if (doc_.joints.size() >= options_.limits.max_joints) {
    Error(DiagCode::kLimitExceeded, keyword.begin,
          "more than " + std::to_string(options_.limits.max_joints) + " joints (limit max_joints)");
    return false;
  }
  if (stack.size() >= options_.limits.max_depth) {
    Error(DiagCode::kBvhDepthLimit, keyword.begin,
          "hierarchy deeper than " + std::to_string(options_.limits.max_depth) + " levels (limit max_depth)");
    return false;
  }
  Token t;
  std::string name;
  if (!ReadJointName(keyword, root, t, name)) return false;
  const int32_t index = static_cast<int32_t>(doc_.joints.size());
  const auto [it, inserted] = names_.emplace(name, index);
  if (!inserted) {
    Error(DiagCode::kBvhDuplicateName, t.begin,
          "duplicate joint name " + Quoted(name) + " (first at line " +
              std::to_string(doc_.joints[static_cast<size_t>(it->second)].where.line) + ")");
    return false;
  }
  BvhDocument::Joint joint;
  joint.name = std::move(name);
  joint.is_root_keyword = root;
  joint.parent = stack.empty() ? -1 : stack.back().joint;
  joint.where = locator_.At(keyword.begin);
  doc_.joints.push_back(std::move(joint));
  if (!stack.empty()) stack.back().has_children = true;
  Block block;
  block.joint = index;
  stack.push_back(block);
  return true;
}

// The name after ROOT/JOINT (its words up to the line end or a brace, joined by one space)
// and the '{' after it, with warnings about the name; `t` is the name's first token.
bool Parser::ReadJointName(const Token& keyword, bool root, Token& t, std::string& name) {
  t = Next();
  if (failed_) return false;
  if (t.eof || t.newline_before || Classify(t.text) == Keyword::kOpen || Classify(t.text) == Keyword::kClose) {
    if (t.eof && !t.newline_before) {
      Error(DiagCode::kBvhUnexpectedEof, t.begin, "end of file after " + std::string(keyword.text));
    } else {
      Error(DiagCode::kBvhEmptyName, keyword.end, std::string(root ? "ROOT" : "JOINT") + " without a name");
    }
    return false;
  }
  name = std::string(t.text);
  size_t name_end = t.end;
  bool spaced = false;
  for (;;) {
    const Token more = Peek();
    if (failed_) return false;
    if (more.eof || more.newline_before || more.text == "{" || more.text == "}") break;
    if (name.size() + 1 + more.text.size() > options_.limits.max_token_bytes) {
      Error(DiagCode::kLimitExceeded, more.begin, "joint name exceeds the token limit");
      return false;
    }
    Next();
    name += ' ';
    name += more.text;
    name_end = more.end;
    spaced = true;
  }
  const Token open = Next();
  if (failed_) return false;
  if (open.text != "{") {
    if (open.eof) {
      Error(DiagCode::kBvhUnexpectedEof, open.begin, "end of file after joint name " + Quoted(name));
    } else {
      Error(DiagCode::kBvhUnexpectedToken, open.begin, "expected '{' after joint name " + Quoted(name) + ", found " + Quoted(open.text));
    }
    return false;
  }
  if (open.begin == name_end) {
    Warning(DiagCode::kBvhUnexpectedToken, open.begin, "'{' attached to joint name " + Quoted(name));
  }
  if (spaced) Warning(DiagCode::kBvhSuspiciousName, t.begin, "joint name " + Quoted(name) + " contains spaces");
  bool control = false;
  for (char c : name) control |= static_cast<unsigned char>(c) < 0x20 || c == 0x7f;
  if (control) Warning(DiagCode::kBvhSuspiciousName, t.begin, "joint name " + Quoted(name) + " contains control characters");
  if (!IsValidUtf8(name)) Warning(DiagCode::kBvhSuspiciousName, t.begin, "joint name " + Quoted(name) + " is not valid UTF-8");
  return true;
}

bool Parser::ParseHierarchy() {
  Token t = Next();
  if (failed_) return false;
  if (t.eof) {
    Error(DiagCode::kBvhUnexpectedEof, t.begin, "empty file: expected HIERARCHY");
    return false;
  }
  if (Classify(t.text) != Keyword::kHierarchy) {
    Error(DiagCode::kBvhUnexpectedToken, t.begin, "expected HIERARCHY, found " + Quoted(t.text));
    return false;
  }
  std::vector<Block> stack;
  for (;;) {
    t = Next();
    if (failed_) return false;
    if (t.eof) {
      ReportHierarchyEof(t, stack);
      return false;
    }
    const Keyword kw = Classify(t.text);
    const Step step = stack.empty()             ? TopLevelItem(t, kw, stack)
                      : stack.back().end_site ? EndSiteItem(t, kw, stack)
                                              : JointItem(t, kw, stack);
    if (step != Step::kNext) return step == Step::kMotion;
  }
}

void Parser::ReportHierarchyEof(const Token& t, const std::vector<Block>& stack) {
  if (!stack.empty()) {
    const Block& b = stack.back();
    Error(DiagCode::kBvhUnexpectedEof, t.begin,
          "end of file inside " + (b.end_site ? "an End Site of " : std::string()) + JointLabel(b.joint) + ": missing '}'");
  } else if (doc_.joints.empty()) {
    Error(DiagCode::kBvhNoRoot, t.begin, "the hierarchy has no ROOT");
  } else {
    Error(DiagCode::kBvhMissingMotion, t.begin, "no MOTION section after the hierarchy");
  }
}

Parser::Step Parser::TopLevelItem(const Token& t, Keyword kw, std::vector<Block>& stack) {
  switch (kw) {
    case Keyword::kRoot: return OpenJoint(t, true, stack) ? Step::kNext : Step::kFailed;
    case Keyword::kMotion:
      if (doc_.joints.empty()) {
        Error(DiagCode::kBvhNoRoot, t.begin, "the hierarchy has no ROOT");
        return Step::kFailed;
      }
      return Step::kMotion;
    case Keyword::kClose: Error(DiagCode::kBvhUnexpectedToken, t.begin, "unmatched '}'"); return Step::kFailed;
    case Keyword::kHierarchy: Error(DiagCode::kBvhDuplicateSection, t.begin, "second HIERARCHY keyword"); return Step::kFailed;
    default:
      Error(DiagCode::kBvhUnexpectedToken, t.begin, "expected ROOT or MOTION, found " + Quoted(t.text));
      return Step::kFailed;
  }
}

Parser::Step Parser::EndSiteItem(const Token& t, Keyword kw, std::vector<Block>& stack) {
  Block& block = stack.back();
  const int32_t joint_index = block.joint;
  BvhDocument::EndSite& site = doc_.joints[static_cast<size_t>(joint_index)].end_sites.back();
  switch (kw) {
    case Keyword::kOffset:
      if (block.has_offset) {
        Error(DiagCode::kBvhDuplicateSection, t.begin, "second OFFSET in the End Site of " + JointLabel(joint_index));
        return Step::kFailed;
      }
      if (!ReadOffset(site.offset, "the End Site of " + JointLabel(joint_index))) return Step::kFailed;
      block.has_offset = true;
      return Step::kNext;
    case Keyword::kClose:
      if (!block.has_offset) {
        Error(DiagCode::kBvhMissingOffset, t.begin, "End Site of " + JointLabel(joint_index) + " has no OFFSET");
        return Step::kFailed;
      }
      stack.pop_back();
      return Step::kNext;
    case Keyword::kMotion:
      Error(DiagCode::kBvhUnexpectedToken, t.begin, "MOTION inside the End Site of " + JointLabel(joint_index) + ": missing '}'");
      return Step::kFailed;
    default:
      Error(DiagCode::kBvhUnexpectedToken, t.begin,
            Quoted(t.text) + " inside the End Site of " + JointLabel(joint_index) + " (only OFFSET is allowed)");
      return Step::kFailed;
  }
}

// False (with an error) for a second OFFSET or CHANNELS in a joint, or one after a child block.
bool Parser::CheckJointSection(const Token& t, const Block& block, bool seen, const char* section) {
  if (seen) {
    Error(DiagCode::kBvhDuplicateSection, t.begin, std::string("second ") + section + " in " + JointLabel(block.joint));
    return false;
  }
  if (block.has_children) {
    Error(DiagCode::kBvhUnexpectedToken, t.begin, std::string(section) + " after a child block of " + JointLabel(block.joint));
    return false;
  }
  return true;
}

Parser::Step Parser::JointItem(const Token& t, Keyword kw, std::vector<Block>& stack) {
  Block& block = stack.back();
  const int32_t joint_index = block.joint;
  BvhDocument::Joint& joint = doc_.joints[static_cast<size_t>(joint_index)];
  switch (kw) {
    case Keyword::kOffset:
      if (!CheckJointSection(t, block, block.has_offset, "OFFSET")) return Step::kFailed;
      if (block.has_channels) {
        Warning(DiagCode::kBvhUnexpectedToken, t.begin, "OFFSET after CHANNELS in " + JointLabel(joint_index));
      }
      if (!ReadOffset(joint.offset, JointLabel(joint_index))) return Step::kFailed;
      block.has_offset = true;
      return Step::kNext;
    case Keyword::kChannels:
      if (!CheckJointSection(t, block, block.has_channels, "CHANNELS")) return Step::kFailed;
      if (!ReadChannels(t, joint)) return Step::kFailed;
      block.has_channels = true;
      return Step::kNext;
    case Keyword::kJoint:
      if (!block.has_offset) {
        Error(DiagCode::kBvhMissingOffset, t.begin, JointLabel(joint_index) + " has no OFFSET before its children");
        return Step::kFailed;
      }
      return OpenJoint(t, false, stack) ? Step::kNext : Step::kFailed;
    case Keyword::kRoot:
      Error(DiagCode::kBvhUnexpectedToken, t.begin, "ROOT inside " + JointLabel(joint_index));
      return Step::kFailed;
    case Keyword::kEnd: return OpenEndSite(t, stack) ? Step::kNext : Step::kFailed;
    case Keyword::kClose:
      if (!block.has_offset) {
        Error(DiagCode::kBvhMissingOffset, t.begin, JointLabel(joint_index) + " has no OFFSET");
        return Step::kFailed;
      }
      if (!block.has_children) {
        Note(DiagCode::kBvhMissingEndSite, joint.where, "leaf " + JointLabel(joint_index) + " has no End Site");
      }
      stack.pop_back();
      return Step::kNext;
    case Keyword::kMotion:
      Error(DiagCode::kBvhUnexpectedToken, t.begin, "MOTION inside " + JointLabel(joint_index) + ": missing '}'");
      return Step::kFailed;
    case Keyword::kHierarchy:
      Error(DiagCode::kBvhDuplicateSection, t.begin, "HIERARCHY inside " + JointLabel(joint_index));
      return Step::kFailed;
    case Keyword::kOpen:
      Error(DiagCode::kBvhUnexpectedToken, t.begin, "unexpected '{' in " + JointLabel(joint_index));
      return Step::kFailed;
    case Keyword::kOther:
      Error(DiagCode::kBvhUnexpectedToken, t.begin, "unexpected " + Quoted(t.text) + " in " + JointLabel(joint_index));
      return Step::kFailed;
  }
  return Step::kNext;
}

// "End Site {" after its "End" keyword: a block for the End Site of the joint on top.
bool Parser::OpenEndSite(const Token& end, std::vector<Block>& stack) {
  const int32_t joint_index = stack.back().joint;
  const Token site = Next();
  if (failed_) return false;
  if (!EqualsNoCase(site.text, "site")) {
    Error(DiagCode::kBvhUnexpectedToken, site.begin, "expected 'Site' after 'End', found " + Quoted(site.text));
    return false;
  }
  const Token open = Next();
  if (failed_) return false;
  if (open.text != "{") {
    Error(DiagCode::kBvhUnexpectedToken, open.begin, "expected '{' after End Site, found " + Quoted(open.text));
    return false;
  }
  if (!stack.back().has_offset) {
    Error(DiagCode::kBvhMissingOffset, end.begin, JointLabel(joint_index) + " has no OFFSET before its End Site");
    return false;
  }
  if (stack.size() >= options_.limits.max_depth) {
    Error(DiagCode::kBvhDepthLimit, end.begin, "hierarchy deeper than " + std::to_string(options_.limits.max_depth) + " levels");
    return false;
  }
  BvhDocument::EndSite end_site;
  end_site.where = locator_.At(end.begin);
  doc_.joints[static_cast<size_t>(joint_index)].end_sites.push_back(std::move(end_site));
  stack.back().has_children = true;
  Block block;
  block.joint = joint_index;
  block.end_site = true;
  stack.push_back(block);
  return true;
}

// Matches `first_word` [whitespace `second_word`] [horizontal space] ':' case-insensitively.
bool Parser::ExpectLabel(std::string_view first_word, std::string_view second_word, const char* label) {
  while (pos_ < text_.size() && IsSpace(text_[pos_])) ++pos_;
  const size_t start = pos_;
  auto match = [&](std::string_view word) {
    if (text_.size() - pos_ < word.size() || !EqualsNoCase(text_.substr(pos_, word.size()), word)) return false;
    pos_ += word.size();
    return true;
  };
  bool ok = match(first_word);
  if (ok && !second_word.empty()) {
    const size_t before = pos_;
    while (pos_ < text_.size() && IsHSpace(text_[pos_])) ++pos_;
    ok = pos_ > before && match(second_word);
  }
  if (ok) {
    while (pos_ < text_.size() && IsHSpace(text_[pos_])) ++pos_;
    ok = pos_ < text_.size() && text_[pos_] == ':';
    if (ok) ++pos_;
  }
  if (!ok) {
    if (start >= text_.size()) {
      Error(DiagCode::kBvhUnexpectedEof, start, std::string("end of file: expected '") + label + "'");
    } else {
      size_t e = start;
      while (e < text_.size() && !IsSpace(text_[e])) ++e;
      Error(DiagCode::kBvhUnexpectedToken, start,
            std::string("expected '") + label + "', found " + Quoted(text_.substr(start, e - start)));
    }
  }
  return ok;
}

Parser::Token Parser::ReadValueToken() {
  Token t;
  while (pos_ < text_.size() && IsHSpace(text_[pos_])) ++pos_;
  t.begin = pos_;
  while (pos_ < text_.size() && !IsSpace(text_[pos_])) ++pos_;
  t.end = pos_;
  t.eof = t.begin == t.end;
  t.text = text_.substr(t.begin, t.end - t.begin);
  return t;
}

bool Parser::ParseMotion() {
  Token frames_token;
  uint64_t declared = 0;
  if (!ParseFrameCount(frames_token, declared)) return false;
  if (!ParseFrameTime()) return false;
  // A lazy parse's header must lie in the text read in at once (the tokens read up to pos_).
  if (lazy_ && std::max(high_water_, pos_ + 1) > head_) {
    incomplete_ = true;
    return false;
  }
  const char* const p = text_.data() + pos_;
  if (doc_.channel_count == 0) {
    if (!Need(pos_, text_.size(), true)) return false;
    return ParseNoChannelMotion(frames_token, declared, p);
  }
  return ParseRows(frames_token, declared, p);
}

// "Frames: N" within the limits.
bool Parser::ParseFrameCount(Token& frames_token, uint64_t& declared) {
  if (!ExpectLabel("frames", {}, "Frames:")) return false;
  frames_token = ReadValueToken();
  if (frames_token.eof) {
    Error(DiagCode::kBvhBadInteger, frames_token.begin, "expected a frame count after 'Frames:'");
    return false;
  }
  const IntStatus status = ParseStrictInt(frames_token.text, declared);
  if (status == IntStatus::kBad) {
    Error(DiagCode::kBvhBadInteger, frames_token.begin,
          "frame count " + Quoted(frames_token.text) + " is not a non-negative integer (digits only)");
    return false;
  }
  if (status == IntStatus::kOverflow || declared > options_.limits.max_frames) {
    Error(DiagCode::kLimitExceeded, frames_token.begin,
          "Frames: " + std::string(frames_token.text.substr(0, 24)) + " exceeds the limit of " +
              std::to_string(options_.limits.max_frames) + " frames (max_frames)");
    return false;
  }
  if (status == IntStatus::kLeadingZero) {
    Warning(DiagCode::kBvhBadInteger, frames_token.begin, "leading zeros in frame count " + Quoted(frames_token.text));
  }
  const uint64_t cc = doc_.channel_count;
  if (cc > 0 && declared * cc > options_.limits.max_values) {
    Error(DiagCode::kLimitExceeded, frames_token.begin,
          "Frames: " + std::to_string(declared) + " x " + std::to_string(cc) + " channels exceeds the limit of " +
              std::to_string(options_.limits.max_values) + " values (max_values)");
    return false;
  }
  doc_.declared_frames = static_cast<int64_t>(declared);
  return true;
}

// "Frame Time: t" alone on its line.
bool Parser::ParseFrameTime() {
  if (!ExpectLabel("frame", "time", "Frame Time:")) return false;
  const Token time_token = ReadValueToken();
  double frame_time = 0;
  if (time_token.eof || !ParseDoubleToken(time_token.text, frame_time)) {
    Error(DiagCode::kBvhBadFrameTime, time_token.begin,
          "expected a number after 'Frame Time:', found " + (time_token.eof ? std::string("nothing") : Quoted(time_token.text)));
    return false;
  }
  if (!std::isfinite(frame_time) || !(frame_time >= 1e-6)) {
    Error(DiagCode::kBvhBadFrameTime, time_token.begin,
          "Frame Time " + Quoted(time_token.text) + " must be finite and at least 1e-6 seconds");
    return false;
  }
  doc_.frame_time_s = frame_time;
  doc_.frame_time_text = std::string(time_token.text);
  // The rest of the Frame Time line must be empty.
  while (pos_ < text_.size() && IsHSpace(text_[pos_])) ++pos_;
  if (pos_ < text_.size() && !IsNewline(text_[pos_])) {
    Error(DiagCode::kBvhUnexpectedToken, pos_, "unexpected text after the Frame Time value");
    return false;
  }
  return true;
}

// A hierarchy without channels: no values may follow; the frames are only counted.
bool Parser::ParseNoChannelMotion(const Token& frames_token, uint64_t declared, const char* p) {
  const char* const base = text_.data();
  const char* const end = base + text_.size();
  const char* q = p;
  while (q < end && IsSpace(*q)) ++q;
  if (q < end) {
    Error(DiagCode::kBvhChannelCount, static_cast<size_t>(q - base), "motion values present but the hierarchy has no channels");
    return false;
  }
  const uint64_t remaining = static_cast<uint64_t>(end - p);
  if (declared > remaining) {
    Warning(DiagCode::kBvhFrameCountMismatch, frames_token.begin,
            "Frames: declares " + std::to_string(declared) + " frames of 0 channels but only " + std::to_string(remaining) +
                " line breaks can follow; keeping 0");
    doc_.frame_count = 0;
  } else {
    doc_.frame_count = static_cast<int64_t>(declared);
  }
  return true;
}

// Every complete motion row from `p` on (see ParseBvh for the frame count kept).
bool Parser::ParseRows(const Token& frames_token, uint64_t declared, const char* p) {
  const char* const base = text_.data();
  const char* const end = base + text_.size();
  const uint64_t cc = doc_.channel_count;
  // Rows cannot outnumber what the remaining bytes can hold ("0 " per value at least).
  auto plausible_rows = [&](const char* from) { return static_cast<uint64_t>(end - from) / (2 * cc) + 1; };
  uint64_t capacity_rows = std::min<uint64_t>(declared, plausible_rows(p));
  const bool first_only = options_.rows == ClipFrames::kFirst;
  if (first_only) {
    capacity_rows = 1;
    doc_.first_row_only = true;
    doc_.first_huge_frame.assign(static_cast<size_t>(cc), -1);
    doc_.first_huge_value.assign(static_cast<size_t>(cc), 0.0);
  }
  // Reserved, not resized: each row is parsed into `row` and appended, so no page of the motion
  // is written twice (zero-filled, then overwritten).
  std::vector<double>& motion = doc_.motion;
  motion.reserve(static_cast<size_t>(capacity_rows * cc));
  AdviseHugePages(motion.data(), motion.capacity() * sizeof(double));
  std::vector<double> row(static_cast<size_t>(cc));
  uint64_t rows = 0;
  const uint64_t max_rows = std::min<uint64_t>(options_.limits.max_frames, options_.limits.max_values / cc);
  ProgressStage progress("reading", end - p);
  const char* const rows_begin = p;
  // The clean rows first (ReadCleanRows, on one thread too: 9% faster than ReadRow's loop
  // below for CMU 01_01), on every worker for a large file; this loop reads from the first row
  // that is not clean, with its messages. Only where the remaining bytes cannot hold more rows
  // than the limits allow: otherwise this loop reads every row and reports the limit.
  const int threads = static_cast<size_t>(end - p) >= kParallelRowBytes ? skin::ResolveThreadCount(options_.threads) : 1;
  const bool clean_first = plausible_rows(p) <= max_rows;
  // At most 4x the remaining bytes (8 per value, 2 bytes of text at least): backed as it fills
  // (RowBacking), here and in ReadRowsInParallel.
  if (clean_first) {
    p = ReadRowsInParallel(p, threads, first_only, rows, progress);
    capacity_rows = std::max(capacity_rows, rows);  // grown past it: the next row checks the limit
    // A share stopped early: the rows from there on, which the later shares read and gave back,
    // are read again.
    if (!lazy_ && p < end && options_.text_needed && !options_.text_needed(static_cast<size_t>(p - base), text_.size())) {
      Error(DiagCode::kIo, static_cast<size_t>(p - base), "the file changed while it was read");
      return false;
    }
  }
  // A lazy parse reads in the rest for the loop below (rare: a row with a message, or limits).
  if (!Need(static_cast<size_t>(p - base), text_.size(), true)) return false;
  TextTrail trail(options_.text_read, static_cast<size_t>(p - base));
  RowBacking backing;
  for (;;) {
    progress.Update(p - rows_begin);
    trail.Advance(static_cast<size_t>(p - base));
    if (!first_only) backing.Ahead(motion);
    while (p < end && IsSpace(*p)) ++p;
    if (p >= end) break;
    if ((*p == 'H' || *p == 'h') && end - p >= 9 && EqualsNoCase(std::string_view(p, 9), "hierarchy")) {
      Warning(DiagCode::kBvhTrailingData, static_cast<size_t>(p - base),
              "a second HIERARCHY after the motion data (concatenated files?); ignored from here");
      break;
    }
    if (rows == capacity_rows || (first_only && rows >= max_rows)) {
      if (rows >= max_rows) {
        Error(DiagCode::kLimitExceeded, static_cast<size_t>(p - base),
              "more than " + std::to_string(max_rows) + " motion rows (limits max_frames / max_values)");
        return false;
      }
      if (!first_only) {  // else nothing more is stored
        capacity_rows = std::min<uint64_t>({std::max<uint64_t>(capacity_rows * 2, 16), rows + plausible_rows(p), max_rows});
        motion.reserve(static_cast<size_t>(capacity_rows * cc));
        AdviseHugePages(motion.data(), motion.capacity() * sizeof(double));
      }
    }
    const RowEnd row_end = ReadRow(p, rows, row.data());
    if (row_end == RowEnd::kFailed) return false;
    if (row_end == RowEnd::kDropped) break;
    if (first_only) internal::NoteHugeValues(row, static_cast<int64_t>(rows), doc_.first_huge_frame, doc_.first_huge_value);
    if (!first_only || rows == 0) motion.insert(motion.end(), row.begin(), row.end());
    ++rows;
  }
  doc_.frame_count = static_cast<int64_t>(rows);
  if (rows != declared) {
    Warning(DiagCode::kBvhFrameCountMismatch, frames_token.begin,
            "Frames: declares " + std::to_string(declared) + " but " + std::to_string(rows) +
                " complete motion rows are present; keeping " + std::to_string(rows));
  }
  return true;
}

// Appends `from` to `to` and empties it. Where `from` holds kReleaseMovedBytes or more and fits
// `to`'s capacity, window by window: each window of `to` backed at once, each of `from` given
// back once copied, so that the two never hold the moved values twice (the second share's rows
// of a 56 MB BVH: 27 MiB). Smaller buffers are copied whole and freed as they are: giving their
// pages back cost more than the copy, in system calls and, for the next parse in the same
// process, in faulting them in again (CMU 01_01 on two threads, parsed again and again: 2.9 ms
// a parse with the release, 0.9 without).
constexpr size_t kReleaseMovedBytes = size_t{8} << 20;
void AppendReleasing(std::vector<double>& to, std::vector<double>& from) {
  if (from.size() * sizeof(double) >= kReleaseMovedBytes && to.capacity() - to.size() >= from.size()) {
    constexpr size_t kWindow = (size_t{4} << 20) / sizeof(double);
    for (size_t first = 0; first < from.size(); first += kWindow) {
      const size_t n = std::min(kWindow, from.size() - first);
      PopulateForWriting(to.data() + to.size(), n * sizeof(double));
      to.insert(to.end(), from.begin() + static_cast<ptrdiff_t>(first), from.begin() + static_cast<ptrdiff_t>(first + n));
      ReleasePages(from.data() + first, n * sizeof(double));
    }
  } else {
    to.insert(to.end(), from.begin(), from.end());
  }
  std::vector<double>().swap(from);
}

// The clean rows from `p` on, in one share of the lines per worker (cut after line breaks).
// Stored rows: the first share's straight into doc_.motion, the others' into their own buffers,
// appended in order. First row only: row 0 stored, and per share the first huge value of each
// channel (NoteHugeValues), merged in order. Returns where the rows stop being clean
// (ReadCleanRows): the end, or the first row the serial loop must read with its messages; `rows`
// counts the rows read. Each value is parsed as the serial loop parses it, so the document does
// not depend on the thread count.
const char* Parser::ReadRowsInParallel(const char* p, int threads, bool first_only, uint64_t& rows, ProgressStage& progress) {
  const char* const end = text_.data() + text_.size();
  const uint32_t cc = doc_.channel_count;
  // At least kShareBytes per share: a worker per core of a large machine for a small file costs
  // more than it reads.
  constexpr size_t kShareBytes = size_t{128} << 10;
  const size_t shares = std::clamp<size_t>(static_cast<size_t>(end - p) / kShareBytes, 1, static_cast<size_t>(threads));
  std::vector<const char*> starts(shares + 1, end);
  starts[0] = p;
  for (size_t i = 1; i < shares; ++i) {
    const char* cut = std::max(starts[i - 1], p + static_cast<ptrdiff_t>(static_cast<size_t>(end - p) / shares * i));
    starts[i] = LineAfter(cut);
    if (!starts[i]) return p;  // an incomplete lazy parse
  }
  struct Share {
    std::vector<double> values;
    uint64_t rows = 0;
    std::vector<int64_t> huge_frame;  // first-row-only documents
    std::vector<double> huge_value;
    const char* stop = nullptr;
    std::exception_ptr failure;
  };
  std::vector<Share> parts(shares);
  // Each share's own buffers, made by the thread that fills them (off the other threads' way).
  auto prepare = [&](size_t i) {
    // The first share's rows go into the reserved rows; the others' into buffers of their part
    // of it, with some slack (grown if need be). Backed as they fill (RowBacking).
    if (first_only) {
      parts[i].huge_frame.assign(cc, -1);
      parts[i].huge_value.assign(cc, 0.0);
    } else if (i > 0) {
      const double share = static_cast<double>(starts[i + 1] - starts[i]) / static_cast<double>(end - p);
      std::vector<double>& values = parts[i].values;
      values.reserve(static_cast<size_t>(share * 1.05 * static_cast<double>(doc_.motion.capacity())) + 16 * cc);
      AdviseHugePages(values.data(), values.capacity() * sizeof(double));
    }
  };
  // Plain threads, the caller reading the first share: the thread pool's first start (TBB's, in
  // ParallelRanges) took 4 ms of an 18 ms `info` of CMU 01_01, more than the second core saves.
  std::atomic<size_t> done{0};
  auto read_share = [&](size_t i) {
    Share& part = parts[i];
    try {
      prepare(i);
      std::vector<double>& out = i == 0 ? doc_.motion : part.values;
      auto on_row = [&](std::span<const double> row) {
        if (!first_only || (i == 0 && part.rows == 0)) out.insert(out.end(), row.begin(), row.end());
        if (first_only) internal::NoteHugeValues(row, static_cast<int64_t>(part.rows), part.huge_frame, part.huge_value);
        ++part.rows;
      };
      TextTrail trail(options_.text_read, static_cast<size_t>(starts[i] - text_.data()));
      size_t at = static_cast<size_t>(starts[i] - text_.data());
      // Nothing is told past the next share's start: a share that ends on blank lines reads on
      // into the next one's, which may not have read them yet.
      const size_t share_end = static_cast<size_t>(starts[i + 1] - text_.data());
      RowBacking backing;
      if (!first_only) backing.Ahead(out);
      auto on_read = [&](size_t bytes) {
        const size_t now = done.fetch_add(bytes) + bytes;
        if (i == 0) progress.Update(static_cast<int64_t>(now));  // a stage belongs to its thread
        at += bytes;
        trail.Advance(std::min(at, share_end));
        if (!first_only) backing.Ahead(out);
      };
      if (!lazy_) {
        part.stop = ReadCleanRows(starts[i], starts[i + 1], end, cc, on_row, on_read);
      } else {
        // A window at a time, each read in (Need) and cut after its last line break, so that each
        // row read lies in it; a line longer than a window, in a larger one.
        const char* q = starts[i];
        const char* const last = starts[i + 1];
        size_t span = kLazyWindowBytes;
        while (q < last) {
          const char* const to = static_cast<size_t>(last - q) > span ? q + span : last;
          if (!Need(static_cast<size_t>(q - text_.data()), static_cast<size_t>(to - text_.data()), false)) break;
          const char* cut = to;
          if (to < last) {
            while (cut > q && !IsNewline(cut[-1])) --cut;
            if (cut == q) {
              span *= 2;
              continue;
            }
          }
          const char* const r = ReadCleanRows(q, cut, to, cc, on_row, on_read);
          q = r;
          if (r < cut) break;  // a row for the serial loop
          span = kLazyWindowBytes;
        }
        part.stop = q;
      }
      // The share's last part of a window too, or every share would hold up to a window of text
      // to the end of the parse.
      trail.Finish(std::min(static_cast<size_t>(part.stop - text_.data()), share_end));
    } catch (...) {  // out of memory in a worker: rethrown on the caller, as on one thread
      part.failure = std::current_exception();
    }
  };
  {
    std::vector<std::jthread> workers;
    std::vector<size_t> on_caller = {0};
    for (size_t i = 1; i < shares; ++i) {
      try {
        workers.emplace_back(read_share, i);
      } catch (const std::system_error&) {  // no thread to be had: the caller reads that share too
        on_caller.push_back(i);
      }
    }
    for (size_t i : on_caller) read_share(i);
  }
  for (const Share& part : parts) {
    if (part.failure) std::rethrow_exception(part.failure);
  }
  rows = 0;
  for (size_t i = 0; i < shares; ++i) {
    Share& part = parts[i];
    if (first_only) {
      for (size_t k = 0; k < cc; ++k) {
        if (part.huge_frame[k] >= 0 && doc_.first_huge_frame[k] < 0) {
          doc_.first_huge_frame[k] = static_cast<int64_t>(rows) + part.huge_frame[k];
          doc_.first_huge_value[k] = part.huge_value[k];
        }
      }
    } else if (i > 0) {
      AppendReleasing(doc_.motion, part.values);
    }
    rows += part.rows;
    if (part.stop < starts[i + 1]) return part.stop;
  }
  return end;
}

// One motion row of channel_count values starting at `p` (moved past it).
Parser::RowEnd Parser::ReadRow(const char*& p, uint64_t row, double* out) {
  const char* const base = text_.data();
  const char* const end = base + text_.size();
  const uint64_t cc = doc_.channel_count;
  const char* const row_start = p;
  for (uint64_t k = 0; k < cc; ++k) {
    if (k > 0) {
      const char* before = p;
      while (p < end && IsHSpace(*p)) ++p;
      if (p >= end || IsNewline(*p)) {
        const char* q = p;
        while (q < end && IsSpace(*q)) ++q;
        if (q >= end) {
          Warning(DiagCode::kBvhChannelCount, static_cast<size_t>(row_start - base),
                  "last motion row (frame " + std::to_string(row) + ") is incomplete: " + std::to_string(k) + " of " +
                      std::to_string(cc) + " values; dropped");
          return RowEnd::kDropped;
        }
        Error(DiagCode::kBvhChannelCount, static_cast<size_t>(p - base),
              "motion row of frame " + std::to_string(row) + " has " + std::to_string(k) + " values, expected " +
                  std::to_string(cc));
        return RowEnd::kFailed;
      }
      if (p == before) {
        Error(DiagCode::kBvhBadNumber, static_cast<size_t>(p - base), "expected whitespace between motion values");
        return RowEnd::kFailed;
      }
    }
    const RowEnd value_end = ReadValue(p, row_start, row, out[k]);
    if (value_end != RowEnd::kComplete) return value_end;
  }
  while (p < end && IsHSpace(*p)) ++p;
  if (p < end && !IsNewline(*p)) {
    ReportExtraValues(p, row);
    return RowEnd::kFailed;
  }
  return RowEnd::kComplete;
}

// One motion value at `p` (moved past it); the clean path first.
Parser::RowEnd Parser::ReadValue(const char*& p, const char* row_start, uint64_t row, double& out) {
  const char* const base = text_.data();
  const char* const end = base + text_.size();
  // The clean value first, read as the parallel shares read it; what it declines (a '+', a
  // number cut or bad, a non-finite value) is read again here with its diagnostic.
  if (const char* q = ReadCleanValue(p, end, out)) {
    p = q;
    return RowEnd::kComplete;
  }
  auto result = fast_float::from_chars(p, end, out);
  if (result.ec != std::errc() || (result.ptr < end && !IsSpace(*result.ptr))) {
    const char* token_end = p;
    while (token_end < end && !IsSpace(*token_end)) ++token_end;
    double v = 0;
    if (ParseDoubleToken(std::string_view(p, static_cast<size_t>(token_end - p)), v)) {
      out = v;  // a leading '+'
      result.ptr = token_end;
    } else if (token_end >= end) {
      Warning(DiagCode::kBvhChannelCount, static_cast<size_t>(row_start - base),
              "last motion row (frame " + std::to_string(row) + ") is cut off in a number; dropped");
      return RowEnd::kDropped;
    } else {
      Error(DiagCode::kBvhBadNumber, static_cast<size_t>(p - base),
            "bad number " + Quoted(std::string_view(p, static_cast<size_t>(token_end - p))) + " in the motion row of frame " +
                std::to_string(row));
      return RowEnd::kFailed;
    }
  }
  if (!std::isfinite(out)) {
    Error(DiagCode::kBvhNonFinite, static_cast<size_t>(p - base),
          "non-finite motion value " + Quoted(std::string_view(p, static_cast<size_t>(result.ptr - p))) + " in frame " +
              std::to_string(row));
    return RowEnd::kFailed;
  }
  p = result.ptr;
  return RowEnd::kComplete;
}

// The error for a row with more values than channels, counting them up to the line end.
void Parser::ReportExtraValues(const char* p, uint64_t row) {
  const char* const end = text_.data() + text_.size();
  uint64_t extra = 0;
  for (const char* q = p; q < end && !IsNewline(*q);) {
    while (q < end && IsHSpace(*q)) ++q;
    if (q >= end || IsNewline(*q)) break;
    ++extra;
    while (q < end && !IsSpace(*q)) ++q;
  }
  Error(DiagCode::kBvhChannelCount, static_cast<size_t>(p - text_.data()),
        "motion row of frame " + std::to_string(row) + " has " + std::to_string(doc_.channel_count + extra) +
            " values, expected " + std::to_string(doc_.channel_count));
}

std::optional<BvhDocument> Parser::Run() {
  if (!CheckEncoding()) return std::nullopt;
  if (!ParseHierarchy()) return std::nullopt;
  if (!ParseMotion()) return std::nullopt;
  return std::move(doc_);
}

}  // namespace

const char* BvhChannelName(BvhChannel channel) {
  static constexpr const char* kNames[] = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};
  return kNames[static_cast<int>(channel)];
}

std::optional<BvhChannel> BvhChannelFromName(std::string_view name) {
  if (name.size() != 9) return std::nullopt;
  const char axis = Lower(name[0]);
  if (axis < 'x' || axis > 'z') return std::nullopt;
  const int a = axis - 'x';
  const std::string_view rest = name.substr(1);
  if (EqualsNoCase(rest, "position")) return static_cast<BvhChannel>(a);
  if (EqualsNoCase(rest, "rotation")) return static_cast<BvhChannel>(3 + a);
  return std::nullopt;
}

ParseResult<BvhDocument> ParseBvh(std::string_view text, std::string_view file_name, const BvhParseOptions& options) {
  ParseResult<BvhDocument> result;
  const bool lazy = options.text_loaded_end < text.size() && options.text_needed;
  if (lazy) {
    {  // the attempt's rows are gone before all of the text is read in below
      Parser attempt(text, file_name, options, result.diagnostics);
      std::optional<BvhDocument> doc = attempt.Run();
      if (doc && !attempt.incomplete() && !result.diagnostics.HasErrors()) {
        if (options.strict) result.diagnostics.PromoteWarnings();
        if (!result.diagnostics.HasErrors()) result.value = std::move(doc);
        return result;
      }
    }
    // Parsed again, all of the text in memory, for the document and messages of the whole text.
    result = ParseResult<BvhDocument>();
    if (!options.text_needed(0, text.size())) {
      result.diagnostics.Error(DiagCode::kIo, SourceLocation::File(file_name), "the file changed while it was read");
      return result;
    }
  }
  BvhParseOptions whole = options;
  whole.text_loaded_end = SIZE_MAX;
  if (lazy) whole.text_first_nul.reset();  // a lazy buffer's covers its head alone
  Parser parser(text, file_name, whole, result.diagnostics);
  std::optional<BvhDocument> doc = parser.Run();
  if (options.strict) result.diagnostics.PromoteWarnings();
  if (doc && !result.diagnostics.HasErrors()) result.value = std::move(doc);
  return result;
}

}  // namespace mocap::formats
