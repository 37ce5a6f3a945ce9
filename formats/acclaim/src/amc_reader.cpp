// SPDX-License-Identifier: MIT
// AMC reader: text + its AsfDocument -> AmcDocument (values as written).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "asf_amc_text.h"
#include "mocap/base/huge_pages.h"
#include "mocap/base/number_text.h"
#include "mocap/base/progress.h"
#include "mocap/formats/asf_amc.h"

namespace mocap::formats {

std::optional<uint32_t> AmcDocument::FindTrack(std::string_view track_name) const {
  if (const std::optional<size_t> i = internal::IndexOfName(tracks, track_name)) return static_cast<uint32_t>(*i);
  return std::nullopt;
}

namespace {

using internal::AcclaimToken;

constexpr int32_t kNoDofs = -1;  // a bone of the ASF without dofs

constexpr bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\f' || c == '\v'; }
constexpr bool IsBlankOrNewline(char c) { return IsBlank(c) || c == '\n' || c == '\r'; }

bool LooksLikeLabel(std::string_view t) {
  size_t i = 0;
  if (!t.empty() && (t[0] == '-' || t[0] == '+')) i = 1;
  if (i >= t.size()) return false;
  for (; i < t.size(); ++i) {
    if (t[i] < '0' || t[i] > '9') return false;
  }
  return true;
}

std::string DofList(const AsfDocument& asf, const std::string& name) {
  std::string out;
  if (name == "root") {
    for (AsfDof d : asf.root.order) out += (out.empty() ? "" : " ") + std::string(AsfDofName(d));
    return out;
  }
  if (auto b = asf.FindBone(name)) {
    for (AsfDof d : asf.bones[static_cast<size_t>(*b)].dofs) out += (out.empty() ? "" : " ") + std::string(AsfDofName(d));
  }
  return out;
}

}  // namespace

std::vector<std::string> AmcFirstFrameBoneNames(std::string_view text) {
  std::vector<std::string> names;
  internal::AcclaimLines lines(text);
  std::string_view line;
  std::vector<AcclaimToken> tok;
  int frames = 0;
  while (lines.Next(line)) {
    internal::SplitTokens(line, tok);
    if (tok.empty() || tok[0].text.front() == '#' || tok[0].text.front() == ':') continue;
    if (tok.size() == 1 && LooksLikeLabel(tok[0].text)) {
      if (++frames > 1) break;
      continue;
    }
    if (frames == 1) names.emplace_back(tok[0].text);
  }
  return names;
}

namespace {

// One pass over an AMC text against its skeleton's track layout.
class AmcParser {
 public:
  AmcParser(std::string_view text, std::string_view file_name, const AsfDocument& asf, const AsfAmcParseOptions& options,
            Diagnostics& diag)
      : file_name_(file_name), asf_(asf), options_(options), diag_(diag), lines_(text), text_size_(text.size()) {}

  AmcDocument Run();

 private:
  SourceLocation Where(uint32_t column) const {
    return internal::AcclaimWhere(file_name_, lines_.line_number(), column, lines_.line_offset());
  }
  void SetUpTracks();
  void HeaderKeyword(std::string_view keyword, uint32_t column);
  bool FrameLabel(std::string_view text, uint32_t column);  // false: stop reading
  bool PlainFrameLabel(std::string_view line) const;
  bool FastBoneLine();
  bool BoneLine();  // false: stop reading
  void ReserveFrames();
  void StartRow();
  void CloseFrame();
  void CompleteLineOrder();

  std::string_view file_name_;
  const AsfDocument& asf_;
  const AsfAmcParseOptions& options_;
  Diagnostics& diag_;
  internal::AcclaimLines lines_;
  size_t text_size_;
  AmcDocument doc_;
  std::unordered_map<std::string_view, int32_t> lookup_;  // track index, or kNoDofs
  uint64_t max_frames_ = 0;
  std::vector<AcclaimToken> tok_;
  std::vector<uint8_t> seen_;  // per track: listed in the current frame
  SourceLocation frame_where_;
  // The current frame's values: in doc_.values, or in later_row_ once the first frame is stored
  // and the later ones are only read (first_frame_only). Each frame starts from the previous one.
  double* row_ = nullptr;
  std::vector<double> later_row_;
  uint64_t first_frame_offset_ = 0;
  bool in_frames_ = false;
  int64_t previous_label_ = 0;
  size_t line_in_frame_ = 0;
};

// Layout: root, then every bone with dofs in :bonedata order.
void AmcParser::SetUpTracks() {
  doc_.tracks.push_back({"root", static_cast<uint32_t>(asf_.root.order.size()), 0});
  for (const AsfBone& b : asf_.bones) {
    if (b.dofs.empty()) continue;
    doc_.tracks.push_back({b.name, static_cast<uint32_t>(b.dofs.size()), 0});
  }
  uint32_t offset = 0;
  for (auto& t : doc_.tracks) {
    t.first_value = offset;
    offset += t.value_count;
  }
  doc_.values_per_frame = offset;
  for (size_t i = 0; i < doc_.tracks.size(); ++i) lookup_[doc_.tracks[i].name] = static_cast<int32_t>(i);
  for (const AsfBone& b : asf_.bones) {
    if (b.dofs.empty()) lookup_.emplace(b.name, kNoDofs);
  }
  const uint32_t vpf = doc_.values_per_frame;
  const uint64_t max_frames_by_values = vpf > 0 ? options_.limits.max_values / vpf : options_.limits.max_frames;
  max_frames_ = std::min<uint64_t>(options_.limits.max_frames, max_frames_by_values);
  seen_.assign(doc_.tracks.size(), 0);
  doc_.first_frame_only = options_.frames == ClipFrames::kFirst && !internal::HasBoneTranslation(asf_);
}

AmcDocument AmcParser::Run() {
  SetUpTracks();
  std::string_view line;
  ProgressStage progress("reading", static_cast<int64_t>(text_size_));
  TextTrail trail(options_.text_read, 0);  // the lines before the current one are done with
  for (;;) {
    if (in_frames_ && FastBoneLine()) {
      progress.Update(static_cast<int64_t>(lines_.line_offset()));
      trail.Advance(lines_.line_offset());
      continue;
    }
    if (!lines_.Next(line)) break;
    progress.Update(static_cast<int64_t>(lines_.line_offset()));
    trail.Advance(lines_.line_offset());
    if (in_frames_ && PlainFrameLabel(line)) {
      if (!FrameLabel(line, 1)) break;
      continue;
    }
    internal::SplitTokens(line, tok_);
    if (tok_.empty()) continue;
    const std::string_view first = tok_[0].text;
    if (first.size() > options_.limits.max_token_bytes) {
      diag_.Error(DiagCode::kLimitExceeded, Where(tok_[0].column), "token exceeds the size limit");
      break;
    }
    if (first.front() == '#') {
      if (!in_frames_) doc_.comments.emplace_back(line);
      continue;
    }
    if (first.front() == ':') {
      HeaderKeyword(first, tok_[0].column);
      continue;
    }
    if (tok_.size() == 1 && (LooksLikeLabel(first) || internal::ParseDouble(first))) {
      if (!FrameLabel(first, tok_[0].column)) break;
      continue;
    }
    if (!in_frames_) {
      diag_.Error(DiagCode::kAmcSyntax, Where(tok_[0].column), "bone line '" + std::string(first) + "' before the first frame number");
      break;
    }
    if (!BoneLine()) break;
  }
  if (!diag_.HasErrors()) CloseFrame();
  if (!diag_.HasErrors() && doc_.frame_labels.empty()) {
    diag_.Error(DiagCode::kAmcEmpty, internal::AcclaimWhere(file_name_, lines_.line_number() > 0 ? lines_.line_number() : 1, 1, 0),
                "no frames");
  }
  CompleteLineOrder();
  return std::move(doc_);
}

void AmcParser::HeaderKeyword(std::string_view keyword, uint32_t column) {
  if (in_frames_) {
    diag_.Error(DiagCode::kAmcSyntax, Where(column), "header keyword '" + std::string(keyword) + "' after the first frame");
    return;
  }
  if (internal::EqualsNoCase(keyword, ":FULLY-SPECIFIED")) {
    doc_.fully_specified = true;
  } else if (internal::EqualsNoCase(keyword, ":DEGREES") || internal::EqualsNoCase(keyword, ":RADIANS")) {
    const AngleUnit u = internal::EqualsNoCase(keyword, ":DEGREES") ? AngleUnit::kDegrees : AngleUnit::kRadians;
    if (doc_.angle_unit && *doc_.angle_unit != u) {
      diag_.Warning(DiagCode::kAmcAngleUnits, Where(column), "both :DEGREES and :RADIANS; the last one wins");
    }
    doc_.angle_unit = u;
    const AngleUnit asf_angle = asf_.units.angle_unit();
    if (u != asf_angle) {
      diag_.Warning(DiagCode::kAmcAngleUnits, Where(column),
                    std::string("AMC declares ") + (u == AngleUnit::kDegrees ? "degrees" : "radians") +
                        " but the ASF :units angle is " + (asf_angle == AngleUnit::kDegrees ? "deg" : "rad") +
                        "; AMC values are read as the AMC declares");
    }
  } else {
    diag_.Warning(DiagCode::kAmcSyntax, Where(column), "unknown header keyword '" + std::string(keyword) + "' ignored");
  }
}

// A frame number line: closes the previous frame and starts a new one holding its values.
bool AmcParser::FrameLabel(std::string_view text, uint32_t column) {
  const auto label = internal::ParseInt(text);
  if (!label) {
    diag_.Error(DiagCode::kAmcFrameNumber, Where(column), "frame number '" + std::string(text) + "' is not an integer in range");
    return false;
  }
  CloseFrame();
  if (doc_.frame_labels.size() == 1 && !doc_.first_frame_only) ReserveFrames();
  if (static_cast<uint64_t>(doc_.frame_labels.size()) >= max_frames_) {
    diag_.Error(DiagCode::kLimitExceeded, Where(column),
                "more than " + std::to_string(max_frames_) + " frames (limit on frames or values)");
    return false;
  }
  if (doc_.frame_labels.empty()) {
    if (*label != 1) {
      diag_.Warning(DiagCode::kAmcFrameNumber, Where(column), "the first frame is numbered " + std::to_string(*label) + ", not 1");
    }
  } else if (*label != previous_label_ + 1 || previous_label_ == INT64_MAX) {
    diag_.Warning(DiagCode::kAmcFrameNumber, Where(column),
                  "frame numbers do not count up by one (" + std::to_string(*label) + " after " +
                      std::to_string(previous_label_) + " is the first); frames are taken in file order");
  }
  previous_label_ = *label;
  if (!in_frames_) first_frame_offset_ = lines_.line_offset();
  in_frames_ = true;
  frame_where_ = Where(column);
  StartRow();
  doc_.frame_labels.push_back(*label);
  std::fill(seen_.begin(), seen_.end(), 0);
  line_in_frame_ = 0;
  return true;
}

// Points row_ at the values of the frame being opened: a new row of doc_.values holding the
// previous one's (zeros for the first), or with first_frame_only after the first, later_row_,
// which holds the previous frame's values already.
void AmcParser::StartRow() {
  const uint32_t vpf = doc_.values_per_frame;
  const size_t base = doc_.values.size();
  if (doc_.frame_labels.empty()) {
    doc_.values.resize(base + vpf, 0.0);
  } else if (doc_.first_frame_only) {
    if (doc_.frame_labels.size() == 1) later_row_ = doc_.values;
    row_ = later_row_.data();
    return;
  } else {
    doc_.values.resize(base + vpf);
    std::copy(doc_.values.begin() + static_cast<std::ptrdiff_t>(base - vpf),
              doc_.values.begin() + static_cast<std::ptrdiff_t>(base), doc_.values.begin() + static_cast<std::ptrdiff_t>(base));
  }
  row_ = doc_.values.data() + base;
}

// A frame number line as files write it: digits alone, as many as an int64 always holds (the
// general path reads it the same way and checks everything else).
bool AmcParser::PlainFrameLabel(std::string_view line) const {
  if (line.empty() || line.size() > 18 || line.size() > options_.limits.max_token_bytes) return false;
  for (char c : line) {
    if (c < '0' || c > '9') return false;
  }
  return true;
}

// The next line when it is a bone line where the first frame's order predicts it, read straight
// from the text (its end found on the way): the bone's name at the start of the line, then
// exactly its number of values, each plain (ParsePlainDecimal) or else a finite ParseDouble,
// separated by blanks. False for anything else, which the general path then reads whole, with
// its diagnostics: it rewrites or rejects whatever values this wrote before giving up.
bool AmcParser::FastBoneLine() {
  if (doc_.frame_labels.size() < 2 || line_in_frame_ >= doc_.line_order.size()) return false;
  const uint32_t t = doc_.line_order[line_in_frame_];
  const AmcDocument::Track& track = doc_.tracks[t];
  const std::string_view name = track.name;
  if (seen_[t] || track.value_count == 0 || name.empty() || name.size() > options_.limits.max_token_bytes ||
      name.front() == '#' || name.front() == ':') {
    return false;
  }
  const std::string_view rest = lines_.Rest();
  if (rest.size() <= name.size() || !IsBlank(rest[name.size()]) || rest.compare(0, name.size(), name) != 0) return false;
  const char* p = rest.data() + name.size();
  const char* const end = rest.data() + rest.size();
  double* out = row_ + track.first_value;
  for (uint32_t k = 0; k < track.value_count; ++k) {
    while (p < end && IsBlank(*p)) ++p;
    if (p == end || IsBlankOrNewline(*p)) return false;
    const char* q = ParsePlainDecimal(p, end, out[k]);
    if (q == nullptr || (q < end && !IsBlankOrNewline(*q))) {
      q = p;
      while (q < end && !IsBlankOrNewline(*q)) ++q;
      const auto v = internal::ParseDouble(std::string_view(p, static_cast<size_t>(q - p)));
      if (!v || !std::isfinite(*v)) return false;
      out[k] = *v;
    }
    p = q;
  }
  while (p < end && IsBlank(*p)) ++p;
  if (p < end && !IsBlankOrNewline(*p)) return false;
  lines_.TakeLine(static_cast<size_t>(p - rest.data()));
  seen_[t] = 1;
  ++line_in_frame_;
  return true;
}

// A bone line of the current frame: "name value...".
bool AmcParser::BoneLine() {
  const std::string_view first = tok_[0].text;
  // Files list bones in the same order every frame: try the first frame's order before hashing.
  int32_t predicted = -1;
  if (doc_.frame_labels.size() > 1 && line_in_frame_ < doc_.line_order.size()) {
    const uint32_t t = doc_.line_order[line_in_frame_];
    if (doc_.tracks[t].name == first) predicted = static_cast<int32_t>(t);
  }
  ++line_in_frame_;
  auto it = predicted >= 0 ? lookup_.end() : lookup_.find(first);
  if (predicted < 0 && it == lookup_.end()) {
    diag_.Error(DiagCode::kAmcUnknownBone, Where(tok_[0].column), "bone '" + std::string(first) + "' is not in the skeleton");
    return diag_.error_count() < 100;
  }
  const size_t nvalues = tok_.size() - 1;
  const int32_t slot = predicted >= 0 ? predicted : it->second;
  if (slot == kNoDofs) {
    if (nvalues != 0) {
      diag_.Error(DiagCode::kAmcValueCount, Where(tok_[1].column),
                  "bone '" + std::string(first) + "' has no dofs in the skeleton but " + std::to_string(nvalues) + " value(s)");
    }
    return true;
  }
  const size_t t = static_cast<size_t>(slot);
  const AmcDocument::Track& track = doc_.tracks[t];
  if (seen_[t]) {
    diag_.Error(DiagCode::kAmcDuplicateBone, Where(tok_[0].column), "bone '" + track.name + "' appears twice in one frame");
    return diag_.error_count() < 100;
  }
  seen_[t] = 1;
  if (doc_.frame_labels.size() == 1) doc_.line_order.push_back(static_cast<uint32_t>(t));
  if (nvalues != track.value_count) {
    const uint32_t col = nvalues > track.value_count ? tok_[track.value_count + 1].column
                                                     : tok_.back().column + static_cast<uint32_t>(tok_.back().text.size());
    diag_.Error(DiagCode::kAmcValueCount, Where(col),
                "bone '" + track.name + "' has " + std::to_string(nvalues) + " value(s), expected " +
                    std::to_string(track.value_count) + " (" + DofList(asf_, track.name) + ")");
    return diag_.error_count() < 100;
  }
  double* out = row_ + track.first_value;
  for (size_t k = 0; k < nvalues; ++k) {
    const auto v = internal::ParseDouble(tok_[k + 1].text);
    if (!v || !std::isfinite(*v)) {
      diag_.Error(DiagCode::kAmcBadNumber, Where(tok_[k + 1].column),
                  "bone '" + track.name + "': '" + std::string(tok_[k + 1].text) + "' is not a finite number");
      break;
    }
    out[k] = *v;
  }
  return diag_.error_count() < 100;
}

// After the first frame: room for the frames the rest of the text holds at that frame's size
// and a quarter more (sizes vary with the digits: 01_01.amc repeated 23 times outgrew the bare
// estimate and doubled), so that the values grow in place, once. Only when that frame takes at
// least the 2 bytes per value ("0 ") a full frame needs, which bounds the reserve at 5 times the
// text's bytes; pages nothing writes stay untouched.
void AmcParser::ReserveFrames() {
  const uint64_t frame_bytes = lines_.line_offset() - first_frame_offset_;
  const uint32_t vpf = doc_.values_per_frame;
  if (vpf == 0 || frame_bytes < 2ull * vpf) return;
  const uint64_t rest = (text_size_ - lines_.line_offset()) / frame_bytes;
  const uint64_t frames = std::min<uint64_t>(max_frames_, rest + rest / 4 + 2);
  doc_.values.reserve(static_cast<size_t>(frames * vpf));
  AdviseHugePages(doc_.values.data(), doc_.values.capacity() * sizeof(double));
}

// Warns about the tracks the frame just read did not list (they hold the previous values).
void AmcParser::CloseFrame() {
  if (doc_.frame_labels.empty()) return;
  for (size_t t = 0; t < doc_.tracks.size(); ++t) {
    if (seen_[t]) continue;
    if (doc_.tracks[t].value_count == 0) continue;
    diag_.Warning(DiagCode::kAmcMissingBone, frame_where_,
                  "bone '" + doc_.tracks[t].name + "' missing from a frame; the previous frame's values are held");
  }
}

// Bones of the first frame in order; those it omits follow in track order.
void AmcParser::CompleteLineOrder() {
  if (doc_.line_order.empty() && doc_.tracks.empty()) return;
  std::vector<uint8_t> listed(doc_.tracks.size(), 0);
  for (uint32_t t : doc_.line_order) listed[t] = 1;
  for (uint32_t t = 0; t < doc_.tracks.size(); ++t) {
    if (!listed[t]) doc_.line_order.push_back(t);
  }
}

}  // namespace

ParseResult<AmcDocument> ParseAmc(std::string_view text, std::string_view file_name, const AsfDocument& asf,
                                  const AsfAmcParseOptions& options) {
  ParseResult<AmcDocument> result;
  Diagnostics& diag = result.diagnostics;
  if (text.size() > options.limits.max_bytes) {
    diag.Error(DiagCode::kLimitExceeded, internal::AcclaimWhere(file_name, 0, 0, 0), "input exceeds the byte limit");
    return result;
  }
  AmcDocument doc = AmcParser(text, file_name, asf, options, diag).Run();
  if (options.strict) diag.PromoteWarnings();
  if (!diag.HasErrors()) result.value = std::move(doc);
  return result;
}

}  // namespace mocap::formats
