// SPDX-License-Identifier: MIT
// AMC reader: text + its AsfDocument -> AmcDocument (values as written).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "asf_amc_text.h"
#include "mocap/formats/asf_amc.h"

namespace mocap::formats {

std::optional<uint32_t> AmcDocument::FindTrack(std::string_view track_name) const {
  for (size_t i = 0; i < tracks.size(); ++i) {
    if (tracks[i].name == track_name) return static_cast<uint32_t>(i);
  }
  return std::nullopt;
}

namespace {

using internal::AcclaimToken;

constexpr int32_t kNoDofs = -1;  // a bone of the ASF without dofs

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

ParseResult<AmcDocument> ParseAmc(std::string_view text, std::string_view file_name, const AsfDocument& asf,
                                  const AsfAmcParseOptions& options) {
  ParseResult<AmcDocument> result;
  Diagnostics& diag = result.diagnostics;
  if (text.size() > options.limits.max_bytes) {
    diag.Error(DiagCode::kLimitExceeded, internal::AcclaimWhere(file_name, 0, 0, 0), "input exceeds the byte limit");
    return result;
  }
  AmcDocument doc;
  // Layout: root, then every bone with dofs in :bonedata order.
  doc.tracks.push_back({"root", static_cast<uint32_t>(asf.root.order.size()), 0});
  for (const AsfBone& b : asf.bones) {
    if (b.dofs.empty()) continue;
    doc.tracks.push_back({b.name, static_cast<uint32_t>(b.dofs.size()), 0});
  }
  uint32_t offset = 0;
  for (auto& t : doc.tracks) {
    t.first_value = offset;
    offset += t.value_count;
  }
  doc.values_per_frame = offset;
  std::unordered_map<std::string_view, int32_t> lookup;
  for (size_t i = 0; i < doc.tracks.size(); ++i) lookup[doc.tracks[i].name] = static_cast<int32_t>(i);
  for (const AsfBone& b : asf.bones) {
    if (b.dofs.empty()) lookup.emplace(b.name, kNoDofs);
  }
  const uint32_t vpf = doc.values_per_frame;
  const uint64_t max_frames_by_values = vpf > 0 ? options.limits.max_values / vpf : options.limits.max_frames;
  const uint64_t max_frames = std::min<uint64_t>(options.limits.max_frames, max_frames_by_values);

  internal::AcclaimLines lines(text);
  std::string_view line;
  std::vector<AcclaimToken> tok;
  std::vector<uint8_t> seen(doc.tracks.size(), 0);
  std::vector<SourceLocation> none;
  SourceLocation frame_where;
  bool in_frames = false;
  int64_t previous_label = 0;
  bool stop = false;
  size_t line_in_frame = 0;
  auto where = [&](uint32_t column) {
    return internal::AcclaimWhere(file_name, lines.line_number(), column, lines.line_offset());
  };
  auto close_frame = [&]() {
    if (doc.frame_labels.empty()) return;
    for (size_t t = 0; t < doc.tracks.size(); ++t) {
      if (seen[t]) continue;
      if (doc.tracks[t].value_count == 0) continue;
      diag.Warning(DiagCode::kAmcMissingBone, frame_where,
                   "bone '" + doc.tracks[t].name + "' missing from a frame; the previous frame's values are held");
    }
  };
  const AngleUnit asf_angle = asf.units.angle_unit();
  while (!stop && lines.Next(line)) {
    internal::SplitTokens(line, tok);
    if (tok.empty()) continue;
    const std::string_view first = tok[0].text;
    if (first.size() > options.limits.max_token_bytes) {
      diag.Error(DiagCode::kLimitExceeded, where(tok[0].column), "token exceeds the size limit");
      break;
    }
    if (first.front() == '#') {
      if (!in_frames) doc.comments.emplace_back(line);
      continue;
    }
    if (first.front() == ':') {
      if (in_frames) {
        diag.Error(DiagCode::kAmcSyntax, where(tok[0].column), "header keyword '" + std::string(first) + "' after the first frame");
        continue;
      }
      if (internal::EqualsNoCase(first, ":FULLY-SPECIFIED")) {
        doc.fully_specified = true;
      } else if (internal::EqualsNoCase(first, ":DEGREES") || internal::EqualsNoCase(first, ":RADIANS")) {
        const AngleUnit u = internal::EqualsNoCase(first, ":DEGREES") ? AngleUnit::kDegrees : AngleUnit::kRadians;
        if (doc.angle_unit && *doc.angle_unit != u) {
          diag.Warning(DiagCode::kAmcAngleUnits, where(tok[0].column), "both :DEGREES and :RADIANS; the last one wins");
        }
        doc.angle_unit = u;
        if (u != asf_angle) {
          diag.Warning(DiagCode::kAmcAngleUnits, where(tok[0].column),
                       std::string("AMC declares ") + (u == AngleUnit::kDegrees ? "degrees" : "radians") +
                           " but the ASF :units angle is " + (asf_angle == AngleUnit::kDegrees ? "deg" : "rad") +
                           "; AMC values are read as the AMC declares");
        }
      } else {
        diag.Warning(DiagCode::kAmcSyntax, where(tok[0].column), "unknown header keyword '" + std::string(first) + "' ignored");
      }
      continue;
    }
    if (tok.size() == 1 && (LooksLikeLabel(first) || internal::ParseDouble(first))) {
      const auto label = internal::ParseInt(first);
      if (!label) {
        diag.Error(DiagCode::kAmcFrameNumber, where(tok[0].column),
                   "frame number '" + std::string(first) + "' is not an integer in range");
        break;
      }
      close_frame();
      if (static_cast<uint64_t>(doc.frame_labels.size()) >= max_frames) {
        diag.Error(DiagCode::kLimitExceeded, where(tok[0].column),
                   "more than " + std::to_string(max_frames) + " frames (limit on frames or values)");
        stop = true;
        break;
      }
      if (doc.frame_labels.empty()) {
        if (*label != 1) {
          diag.Warning(DiagCode::kAmcFrameNumber, where(tok[0].column),
                       "the first frame is numbered " + std::to_string(*label) + ", not 1");
        }
      } else if (*label != previous_label + 1 || previous_label == INT64_MAX) {
        diag.Warning(DiagCode::kAmcFrameNumber, where(tok[0].column),
                     "frame numbers do not count up by one (" + std::to_string(*label) + " after " +
                         std::to_string(previous_label) + " is the first); frames are taken in file order");
      }
      previous_label = *label;
      in_frames = true;
      frame_where = where(tok[0].column);
      const size_t base = doc.values.size();
      if (doc.frame_labels.empty()) {
        doc.values.resize(base + vpf, 0.0);
      } else {
        doc.values.resize(base + vpf);
        std::copy(doc.values.begin() + static_cast<std::ptrdiff_t>(base - vpf),
                  doc.values.begin() + static_cast<std::ptrdiff_t>(base), doc.values.begin() + static_cast<std::ptrdiff_t>(base));
      }
      doc.frame_labels.push_back(*label);
      std::fill(seen.begin(), seen.end(), 0);
      line_in_frame = 0;
      continue;
    }
    if (!in_frames) {
      diag.Error(DiagCode::kAmcSyntax, where(tok[0].column), "bone line '" + std::string(first) + "' before the first frame number");
      break;
    }
    // Files list bones in the same order every frame: try the first frame's order before hashing.
    int32_t predicted = -1;
    if (doc.frame_labels.size() > 1 && line_in_frame < doc.line_order.size()) {
      const uint32_t t = doc.line_order[line_in_frame];
      if (doc.tracks[t].name == first) predicted = static_cast<int32_t>(t);
    }
    ++line_in_frame;
    auto it = predicted >= 0 ? lookup.end() : lookup.find(first);
    if (predicted < 0 && it == lookup.end()) {
      diag.Error(DiagCode::kAmcUnknownBone, where(tok[0].column), "bone '" + std::string(first) + "' is not in the skeleton");
      if (diag.error_count() >= 100) break;
      continue;
    }
    const size_t nvalues = tok.size() - 1;
    const int32_t slot = predicted >= 0 ? predicted : it->second;
    if (slot == kNoDofs) {
      if (nvalues != 0) {
        diag.Error(DiagCode::kAmcValueCount, where(tok[1].column),
                   "bone '" + std::string(first) + "' has no dofs in the skeleton but " + std::to_string(nvalues) + " value(s)");
      }
      continue;
    }
    const size_t t = static_cast<size_t>(slot);
    const AmcDocument::Track& track = doc.tracks[t];
    if (seen[t]) {
      diag.Error(DiagCode::kAmcDuplicateBone, where(tok[0].column), "bone '" + track.name + "' appears twice in one frame");
      if (diag.error_count() >= 100) break;
      continue;
    }
    seen[t] = 1;
    if (doc.frame_labels.size() == 1) doc.line_order.push_back(static_cast<uint32_t>(t));
    if (nvalues != track.value_count) {
      const uint32_t col = nvalues > track.value_count ? tok[track.value_count + 1].column
                                                       : tok.back().column + static_cast<uint32_t>(tok.back().text.size());
      diag.Error(DiagCode::kAmcValueCount, where(col),
                 "bone '" + track.name + "' has " + std::to_string(nvalues) + " value(s), expected " +
                     std::to_string(track.value_count) + " (" + DofList(asf, track.name) + ")");
      if (diag.error_count() >= 100) break;
      continue;
    }
    double* out = doc.values.data() + (doc.values.size() - vpf) + track.first_value;
    for (size_t k = 0; k < nvalues; ++k) {
      const auto v = internal::ParseDouble(tok[k + 1].text);
      if (!v || !std::isfinite(*v)) {
        diag.Error(DiagCode::kAmcBadNumber, where(tok[k + 1].column),
                   "bone '" + track.name + "': '" + std::string(tok[k + 1].text) + "' is not a finite number");
        break;
      }
      out[k] = *v;
    }
    if (diag.error_count() >= 100) break;
  }
  if (!diag.HasErrors()) close_frame();
  if (!diag.HasErrors() && doc.frame_labels.empty()) {
    diag.Error(DiagCode::kAmcEmpty, internal::AcclaimWhere(file_name, lines.line_number() > 0 ? lines.line_number() : 1, 1, 0),
               "no frames");
  }
  // Bones of the first frame in order; those it omits follow in track order.
  if (!doc.line_order.empty() || !doc.tracks.empty()) {
    std::vector<uint8_t> listed(doc.tracks.size(), 0);
    for (uint32_t t : doc.line_order) listed[t] = 1;
    for (uint32_t t = 0; t < doc.tracks.size(); ++t) {
      if (!listed[t]) doc.line_order.push_back(t);
    }
  }
  if (options.strict) diag.PromoteWarnings();
  if (!diag.HasErrors()) result.value = std::move(doc);
  return result;
}

}  // namespace mocap::formats
