// SPDX-License-Identifier: MIT
// ASF reader: text -> AsfDocument. No convention is interpreted here (see asf_canonical.cpp).
#include <cmath>
#include <iterator>
#include <string>
#include <unordered_map>
#include <vector>

#include "asf_amc_text.h"
#include "mocap/formats/asf_amc.h"

namespace mocap::formats {

namespace {
constexpr const char* kAsfDofNames[] = {"tx", "ty", "tz", "rx", "ry", "rz", "l"};  // in AsfDof order
}  // namespace

const char* AsfDofName(AsfDof dof) {
  const size_t i = static_cast<size_t>(dof);
  return i < std::size(kAsfDofNames) ? kAsfDofNames[i] : "?";
}

std::optional<AsfDof> ParseAsfDof(std::string_view name) {
  for (size_t i = 0; i < std::size(kAsfDofNames); ++i) {
    if (internal::EqualsNoCase(name, kAsfDofNames[i])) return static_cast<AsfDof>(i);
  }
  return std::nullopt;
}

std::optional<int32_t> AsfDocument::FindBone(std::string_view bone_name) const {
  if (const std::optional<size_t> i = internal::IndexOfName(bones, bone_name)) return static_cast<int32_t>(*i);
  return std::nullopt;
}

namespace {

using internal::AcclaimToken;
using internal::EqualsNoCase;

enum class Section { kNone, kVersion, kName, kUnits, kDocumentation, kRoot, kBonedata, kHierarchy, kUnknown };

struct NameRef {
  SourceLocation where;
};

class AsfParser {
 public:
  AsfParser(std::string_view text, std::string_view file, const AsfAmcParseOptions& options, Diagnostics& diag)
      : text_(text), file_(file), options_(options), diag_(diag) {}

  std::optional<AsfDocument> Run();

 private:
  SourceLocation Where(uint32_t column) const {
    return internal::AcclaimWhere(file_, line_no_, column, line_offset_);
  }
  SourceLocation Where(const AcclaimToken& t) const { return Where(t.column); }
  void Error(DiagCode code, const SourceLocation& w, std::string msg) { diag_.Error(code, w, std::move(msg)); }
  void Warn(DiagCode code, const SourceLocation& w, std::string msg) { diag_.Warning(code, w, std::move(msg)); }

  bool StartSection(const AcclaimToken& keyword);
  void UnitsLine(std::string_view line);
  // The dofs listed after the key, each once; `unknown` and `repeated` begin the errors for a
  // token that is no allowed dof or repeats one.
  std::vector<AsfDof> DofList(bool allow_length, const char* unknown, const char* repeated);
  void RootLine();
  void BonedataLine(std::string_view line);
  void BoneKeyword(const std::string& key, std::string_view line);
  void HierarchyLine();
  void FinishBone();
  bool Numbers(size_t first, size_t count, double* out, std::string_view what, bool finite = true);
  std::optional<EulerOrder> Order(const AcclaimToken& t);
  void LimitTokens(std::string_view line, size_t skip_keyword);
  bool CheckName(const AcclaimToken& t);
  void Resolve();
  // Parent per bone from :hierarchy (-2: none given) and the location that set it.
  void ResolveParents(std::vector<int32_t>& parent, std::vector<const SourceLocation*>& set_at);
  void CheckCyclesAndDepth(const std::vector<int32_t>& parent, const std::vector<const SourceLocation*>& set_at);
  void SortParentsFirst(const std::vector<int32_t>& parent);

  std::string_view text_;
  std::string_view file_;
  const AsfAmcParseOptions& options_;
  Diagnostics& diag_;
  AsfDocument doc_;

  std::vector<AcclaimToken> tok_;
  uint32_t line_no_ = 0;
  uint64_t line_offset_ = 0;
  Section section_ = Section::kNone;
  bool seen_any_section_ = false;
  bool seen_root_ = false, seen_bonedata_ = false, seen_hierarchy_ = false, seen_units_ = false;
  bool in_block_ = false;
  SourceLocation block_where_;
  bool limits_open_ = false;    // the current bone's last keyword was `limits`
  int limits_pending_ = 0;      // numbers of a half-read pair
  int limits_state_ = 0;        // 0: expect '(' or number, 1: inside parentheses
  bool limits_paren_warned_ = false;
  double limits_first_ = 0.0;
  SourceLocation limits_where_;
  AsfBone bone_;
  bool bone_has_direction_ = false, bone_has_length_ = false;
  std::unordered_map<std::string, int32_t> by_name_;
  std::unordered_map<int64_t, int32_t> by_id_;
  struct HierRef {
    SourceLocation parent;
    std::vector<SourceLocation> children;
  };
  std::vector<HierRef> hier_refs_;
  bool fatal_ = false;  // stop reading (limit hit)
};

bool AsfParser::Numbers(size_t first, size_t count, double* out, std::string_view what, bool finite) {
  if (tok_.size() < first + count) {
    Error(DiagCode::kAsfSyntax, Where(tok_.size() > 0 ? tok_.back().column + static_cast<uint32_t>(tok_.back().text.size()) : 1),
          "'" + std::string(what) + "' needs " + std::to_string(count) + " number(s), found " +
              std::to_string(tok_.size() > first ? tok_.size() - first : 0));
    return false;
  }
  bool ok = true;
  for (size_t i = 0; i < count; ++i) {
    const AcclaimToken& t = tok_[first + i];
    const auto v = internal::ParseDouble(t.text);
    if (!v) {
      Error(DiagCode::kAsfBadNumber, Where(t), "'" + std::string(what) + "': '" + std::string(t.text) + "' is not a number");
      ok = false;
    } else if (finite && !std::isfinite(*v)) {
      Error(DiagCode::kAsfBadNumber, Where(t), "'" + std::string(what) + "': value '" + std::string(t.text) + "' is not finite");
      ok = false;
    } else {
      out[i] = *v;
    }
  }
  return ok;
}

std::optional<EulerOrder> AsfParser::Order(const AcclaimToken& t) {
  const auto order = ParseEulerOrder(t.text);
  if (!order) {
    Error(DiagCode::kAsfBadAxis, Where(t), "axis order '" + std::string(t.text) + "' is not a permutation of XYZ");
    return std::nullopt;
  }
  for (char c : t.text) {
    if (c >= 'a' && c <= 'z') {
      Warn(DiagCode::kAsfBadAxis, Where(t), "axis order '" + std::string(t.text) + "' is lower case; read as " +
                                                EulerOrderName(*order));
      break;
    }
  }
  return order;
}

bool AsfParser::CheckName(const AcclaimToken& t) {
  if (t.text.size() > options_.limits.max_token_bytes) {
    Error(DiagCode::kLimitExceeded, Where(t), "name of " + std::to_string(t.text.size()) + " bytes exceeds the limit of " +
                                                  std::to_string(options_.limits.max_token_bytes));
    return false;
  }
  return true;
}

bool AsfParser::StartSection(const AcclaimToken& keyword) {
  if (in_block_) {
    Error(DiagCode::kAsfSyntax, block_where_, "'begin' has no matching 'end' before " + std::string(keyword.text));
    in_block_ = false;
  }
  seen_any_section_ = true;
  const std::string k = internal::ToLower(keyword.text);
  auto once = [&](bool& seen, Section s, bool fatal_if_twice) {
    if (seen) {
      if (fatal_if_twice) {
        Error(DiagCode::kAsfSyntax, Where(keyword), "section '" + k + "' appears twice");
      } else {
        Warn(DiagCode::kAsfSyntax, Where(keyword), "section '" + k + "' appears twice; the later one wins");
      }
    }
    seen = true;
    section_ = s;
  };
  if (k == ":version") {
    section_ = Section::kVersion;
    doc_.version.clear();
    for (size_t i = 1; i < tok_.size(); ++i) doc_.version += (i > 1 ? " " : "") + std::string(tok_[i].text);
  } else if (k == ":name") {
    section_ = Section::kName;
    doc_.name.clear();
    for (size_t i = 1; i < tok_.size(); ++i) doc_.name += (i > 1 ? " " : "") + std::string(tok_[i].text);
  } else if (k == ":units") {
    once(seen_units_, Section::kUnits, false);
    doc_.has_units = true;
  } else if (k == ":documentation") {
    section_ = Section::kDocumentation;
  } else if (k == ":root") {
    once(seen_root_, Section::kRoot, true);
    doc_.root.where = Where(keyword);
  } else if (k == ":bonedata") {
    once(seen_bonedata_, Section::kBonedata, true);
  } else if (k == ":hierarchy") {
    once(seen_hierarchy_, Section::kHierarchy, true);
  } else {
    Warn(DiagCode::kAsfUnknownKeyword, Where(keyword), "unknown section '" + std::string(keyword.text) + "' skipped");
    section_ = Section::kUnknown;
  }
  return true;
}

void AsfParser::UnitsLine(std::string_view line) {
  const std::string key = internal::ToLower(tok_[0].text);
  if (key == "mass" || key == "length") {
    double v = 0;
    if (!Numbers(1, 1, &v, key)) return;
    if (key == "mass") {
      doc_.units.mass = v;
    } else {
      if (!(v > 0)) Warn(DiagCode::kAsfBadUnits, Where(tok_[1]), "units length " + std::string(tok_[1].text) + " is not positive");
      doc_.units.length = v;
    }
  } else if (key == "angle") {
    if (tok_.size() < 2) {
      Error(DiagCode::kAsfBadUnits, Where(tok_[0]), "'angle' needs 'deg' or 'rad'");
      return;
    }
    const std::string u = internal::ToLower(tok_[1].text);
    if (u == "deg" || u == "degree" || u == "degrees") {
      doc_.units.angle = AngleUnit::kDegrees;
    } else if (u == "rad" || u == "radian" || u == "radians") {
      doc_.units.angle = AngleUnit::kRadians;
    } else {
      Error(DiagCode::kAsfBadUnits, Where(tok_[1]), "unknown angle unit '" + std::string(tok_[1].text) + "'");
    }
  } else {
    const size_t rest = tok_.size() > 1 ? tok_[1].column - 1 : line.size();
    std::string value(line.substr(rest));
    while (!value.empty() && (value.back() == ' ' || value.back() == '\t')) value.pop_back();
    Warn(DiagCode::kAsfBadUnits, Where(tok_[0]), "unknown unit '" + std::string(tok_[0].text) + "' kept as written");
    doc_.units.other.emplace_back(std::string(tok_[0].text), value);
  }
}

std::vector<AsfDof> AsfParser::DofList(bool allow_length, const char* unknown, const char* repeated) {
  std::vector<AsfDof> dofs;
  uint32_t seen = 0;
  for (size_t i = 1; i < tok_.size(); ++i) {
    const auto d = ParseAsfDof(tok_[i].text);
    if (!d || (!allow_length && *d == AsfDof::kL)) {
      Error(DiagCode::kAsfBadDof, Where(tok_[i]), unknown + std::string(tok_[i].text) + "'");
      continue;
    }
    if (seen & (1u << static_cast<int>(*d))) {
      Error(DiagCode::kAsfBadDof, Where(tok_[i]), repeated + std::string(tok_[i].text) + "' repeated");
      continue;
    }
    seen |= 1u << static_cast<int>(*d);
    dofs.push_back(*d);
  }
  return dofs;
}

void AsfParser::RootLine() {
  const std::string key = internal::ToLower(tok_[0].text);
  AsfRoot& root = doc_.root;
  if (key == "order") {
    root.order = DofList(/*allow_length=*/false, "root order: unknown channel '", "root order: channel '");
    if (root.order.size() < 6 && !diag_.HasErrors()) {
      Warn(DiagCode::kAsfBadDof, Where(tok_[0]), "root order lists " + std::to_string(root.order.size()) +
                                                    " of the 6 channels; missing ones keep the rest value");
    }
  } else if (key == "axis") {
    if (tok_.size() < 2) {
      Error(DiagCode::kAsfBadAxis, Where(tok_[0]), "root 'axis' needs an order such as XYZ");
      return;
    }
    if (const auto o = Order(tok_[1])) root.axis = *o;
  } else if (key == "position") {
    Numbers(1, 3, root.position.data(), "position");
  } else if (key == "orientation") {
    Numbers(1, 3, root.orientation.data(), "orientation");
  } else {
    Warn(DiagCode::kAsfUnknownKeyword, Where(tok_[0]), "unknown root keyword '" + std::string(tok_[0].text) + "' ignored");
  }
}

void AsfParser::LimitTokens(std::string_view line, size_t skip_keyword) {
  std::vector<AcclaimToken> parts;
  internal::SplitTokens(line, parts, /*split_parens=*/true);
  for (size_t i = skip_keyword; i < parts.size(); ++i) {
    const AcclaimToken& t = parts[i];
    if (t.text == "(") {
      if (limits_state_ == 1 || limits_pending_ != 0) {
        Warn(DiagCode::kAsfBadLimits, Where(t), "limits: unbalanced '('");
        limits_pending_ = 0;
      }
      limits_state_ = 1;
      continue;
    }
    if (t.text == ")") {
      if (limits_state_ != 1 || limits_pending_ != 0) Warn(DiagCode::kAsfBadLimits, Where(t), "limits: unbalanced ')'");
      limits_state_ = 0;
      limits_pending_ = 0;
      continue;
    }
    std::string_view text = t.text;
    if (!text.empty() && text.back() == ',') text.remove_suffix(1);  // "(-inf, inf)"
    if (text.empty()) continue;
    const auto v = internal::ParseDouble(text);
    if (!v) {
      Error(DiagCode::kAsfBadNumber, Where(t), "limits: '" + std::string(t.text) + "' is not a number");
      continue;
    }
    if (std::isnan(*v)) Warn(DiagCode::kAsfBadLimits, Where(t), "limits: NaN bound in bone '" + bone_.name + "'");
    if (limits_state_ == 0 && !limits_paren_warned_) {
      Warn(DiagCode::kAsfBadLimits, Where(t), "limits: bounds without parentheses in bone '" + bone_.name + "'");
      limits_paren_warned_ = true;
    }
    if (limits_pending_ == 0) {
      limits_first_ = *v;
      limits_pending_ = 1;
    } else {
      if (limits_first_ > *v) {
        Warn(DiagCode::kAsfBadLimits, Where(t), "limits: lower bound above upper bound in bone '" + bone_.name + "'");
      }
      bone_.limits.push_back({limits_first_, *v});
      limits_pending_ = 0;
    }
  }
}

void AsfParser::FinishBone() {
  if (limits_pending_ != 0 || limits_state_ != 0) {
    Warn(DiagCode::kAsfBadLimits, limits_where_, "limits: incomplete pair in bone '" + bone_.name + "'");
  }
  if (!bone_.limits.empty() && bone_.limits.size() != bone_.dofs.size()) {
    Warn(DiagCode::kAsfBadLimits, limits_where_,
         "bone '" + bone_.name + "' has " + std::to_string(bone_.limits.size()) + " limit pair(s) for " +
             std::to_string(bone_.dofs.size()) + " dof(s)");
  }
  limits_open_ = false;
  limits_pending_ = 0;
  limits_state_ = 0;
  limits_paren_warned_ = false;
  if (bone_.name.empty()) {
    Error(DiagCode::kAsfSyntax, bone_.where, "bone has no 'name'");
    return;
  }
  if (!bone_has_direction_) Warn(DiagCode::kAsfBadDirection, bone_.where, "bone has no direction; using 0 0 0");
  if (!bone_has_length_) Warn(DiagCode::kAsfSyntax, bone_.where, "bone has no length; using 0");
  const auto& d = bone_.direction;
  const double norm = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  if (bone_has_direction_ && norm == 0.0 && bone_.length != 0.0) {
    Warn(DiagCode::kAsfBadDirection, bone_.where, "bone '" + bone_.name + "' has direction 0 0 0; it has no extent");
  } else if (bone_has_direction_ && norm > 0.0 && std::abs(norm - 1.0) > 1e-4) {
    Warn(DiagCode::kAsfBadDirection, bone_.where,
         "bone '" + bone_.name + "' direction is not unit length (" + internal::FormatDouble(norm) + "); used as written");
  }
  if (bone_.length < 0) Warn(DiagCode::kAsfBadDirection, bone_.where, "bone '" + bone_.name + "' has a negative length");
  if (EqualsNoCase(bone_.name, "root")) {
    Error(DiagCode::kAsfDuplicateBone, bone_.where, "bone name 'root' is reserved for the root");
    return;
  }
  if (by_name_.count(bone_.name)) {
    Error(DiagCode::kAsfDuplicateBone, bone_.where, "duplicate bone name '" + bone_.name + "'");
    return;
  }
  if (bone_.id) {
    if (auto it = by_id_.find(*bone_.id); it != by_id_.end()) {
      Warn(DiagCode::kAsfDuplicateBone, bone_.where,
           "bone '" + bone_.name + "' repeats id " + std::to_string(*bone_.id) + " of bone '" +
               doc_.bones[static_cast<size_t>(it->second)].name + "'");
    } else {
      by_id_[*bone_.id] = static_cast<int32_t>(doc_.bones.size());
    }
  }
  if (doc_.bones.size() >= options_.limits.max_joints) {
    Error(DiagCode::kLimitExceeded, bone_.where,
          "more than " + std::to_string(options_.limits.max_joints) + " bones (limit)");
    fatal_ = true;
    return;
  }
  by_name_[bone_.name] = static_cast<int32_t>(doc_.bones.size());
  doc_.bones.push_back(std::move(bone_));
}

void AsfParser::BonedataLine(std::string_view line) {
  const std::string key = internal::ToLower(tok_[0].text);
  if (key == "begin") {
    if (in_block_) {
      Error(DiagCode::kAsfSyntax, Where(tok_[0]), "nested 'begin' (the bone begun on line " +
                                                       std::to_string(block_where_.line) + " has no 'end')");
    }
    in_block_ = true;
    block_where_ = Where(tok_[0]);
    bone_ = AsfBone{};
    bone_.where = block_where_;
    bone_has_direction_ = bone_has_length_ = false;
    limits_open_ = false;
    return;
  }
  if (key == "end") {
    if (!in_block_) {
      Error(DiagCode::kAsfSyntax, Where(tok_[0]), "'end' without 'begin'");
      return;
    }
    in_block_ = false;
    FinishBone();
    return;
  }
  if (!in_block_) {
    Error(DiagCode::kAsfSyntax, Where(tok_[0]), "expected 'begin' in :bonedata, found '" + std::string(tok_[0].text) + "'");
    return;
  }
  if (limits_open_ && (tok_[0].text.front() == '(' || limits_state_ == 1 || limits_pending_ != 0)) {
    LimitTokens(line, 0);
    return;
  }
  limits_open_ = false;
  BoneKeyword(key, line);
}

// A keyword line inside a bone's begin/end block.
void AsfParser::BoneKeyword(const std::string& key, std::string_view line) {
  if (key == "id") {
    if (tok_.size() < 2) {
      Error(DiagCode::kAsfSyntax, Where(tok_[0]), "'id' needs a number");
      return;
    }
    const auto id = internal::ParseInt(tok_[1].text);
    if (!id) {
      Error(DiagCode::kAsfBadNumber, Where(tok_[1]), "id '" + std::string(tok_[1].text) + "' is not an integer");
      return;
    }
    bone_.id = *id;
  } else if (key == "name") {
    if (tok_.size() < 2) {
      Error(DiagCode::kAsfSyntax, Where(tok_[0]), "'name' needs a value");
      return;
    }
    if (!CheckName(tok_[1])) return;
    if (tok_.size() > 2) Warn(DiagCode::kAsfSyntax, Where(tok_[2]), "extra text after the bone name ignored");
    bone_.name = std::string(tok_[1].text);
  } else if (key == "direction") {
    if (Numbers(1, 3, bone_.direction.data(), "direction")) bone_has_direction_ = true;
  } else if (key == "length") {
    if (Numbers(1, 1, &bone_.length, "length")) bone_has_length_ = true;
  } else if (key == "axis") {
    if (!Numbers(1, 3, bone_.axis.data(), "axis")) return;
    if (tok_.size() < 5) {
      Error(DiagCode::kAsfBadAxis, Where(tok_.back().column + static_cast<uint32_t>(tok_.back().text.size())),
            "'axis' needs an order such as XYZ after the three angles");
      return;
    }
    if (const auto o = Order(tok_[4])) bone_.axis_order = *o;
  } else if (key == "dof") {
    bone_.dofs = DofList(/*allow_length=*/true, "unknown dof '", "dof '");
    if (tok_.size() == 1) Warn(DiagCode::kAsfBadDof, Where(tok_[0]), "empty 'dof' line");
  } else if (key == "limits") {
    bone_.limits.clear();
    limits_open_ = true;
    limits_pending_ = 0;
    limits_state_ = 0;
    limits_where_ = Where(tok_[0]);
    LimitTokens(line, 1);
  } else if (key == "bodymass" || key == "cofmass") {
    double v = 0;
    if (!Numbers(1, 1, &v, key)) return;
    (key == "bodymass" ? bone_.bodymass : bone_.cofmass) = v;
  } else {
    Warn(DiagCode::kAsfUnknownKeyword, Where(tok_[0]), "unknown bone keyword '" + std::string(tok_[0].text) + "' ignored");
  }
}

void AsfParser::HierarchyLine() {
  if (EqualsNoCase(tok_[0].text, "begin")) {
    if (in_block_) Error(DiagCode::kAsfSyntax, Where(tok_[0]), "nested 'begin' in :hierarchy");
    in_block_ = true;
    block_where_ = Where(tok_[0]);
    return;
  }
  if (EqualsNoCase(tok_[0].text, "end")) {
    if (!in_block_) Error(DiagCode::kAsfSyntax, Where(tok_[0]), "'end' without 'begin' in :hierarchy");
    in_block_ = false;
    section_ = Section::kNone;
    return;
  }
  if (!in_block_) {
    Error(DiagCode::kAsfSyntax, Where(tok_[0]), "expected 'begin' in :hierarchy, found '" + std::string(tok_[0].text) + "'");
    return;
  }
  AsfHierarchyLine h;
  HierRef ref;
  h.where = Where(tok_[0]);
  h.parent = std::string(tok_[0].text);
  ref.parent = h.where;
  for (size_t i = 1; i < tok_.size(); ++i) {
    h.children.emplace_back(tok_[i].text);
    ref.children.push_back(Where(tok_[i]));
  }
  if (h.children.empty()) Warn(DiagCode::kAsfSyntax, h.where, "hierarchy line for '" + h.parent + "' names no children");
  doc_.hierarchy.push_back(std::move(h));
  hier_refs_.push_back(std::move(ref));
}

std::optional<AsfDocument> AsfParser::Run() {
  internal::AcclaimLines lines(text_);
  std::string_view line;
  while (!fatal_ && lines.Next(line)) {
    line_no_ = lines.line_number();
    line_offset_ = lines.line_offset();
    internal::SplitTokens(line, tok_);
    if (tok_.empty()) {
      if (section_ == Section::kDocumentation) doc_.documentation.emplace_back(line);
      continue;
    }
    if (tok_.size() > 0 && tok_[0].text.size() > options_.limits.max_token_bytes) {
      Error(DiagCode::kLimitExceeded, Where(tok_[0]), "token of " + std::to_string(tok_[0].text.size()) +
                                                          " bytes exceeds the limit");
      break;
    }
    if (tok_[0].text.front() == '#') {
      if (!seen_any_section_) doc_.comments.emplace_back(line);
      continue;
    }
    if (tok_[0].text.front() == ':') {
      StartSection(tok_[0]);
      continue;
    }
    switch (section_) {
      case Section::kNone:
        Error(DiagCode::kAsfSyntax, Where(tok_[0]), "text outside any section: '" + std::string(tok_[0].text) + "'");
        break;
      case Section::kVersion:
      case Section::kName:
        Warn(DiagCode::kAsfSyntax, Where(tok_[0]), "unexpected text after the section line ignored");
        break;
      case Section::kUnits: UnitsLine(line); break;
      case Section::kDocumentation: doc_.documentation.emplace_back(line); break;
      case Section::kRoot: RootLine(); break;
      case Section::kBonedata: BonedataLine(line); break;
      case Section::kHierarchy: HierarchyLine(); break;
      case Section::kUnknown: break;
    }
  }
  line_no_ = lines.line_number();
  if (in_block_ && !fatal_) {
    Error(DiagCode::kAsfSyntax, block_where_, "'begin' has no matching 'end' (file ends)");
    in_block_ = false;
  }
  if (fatal_) return std::nullopt;
  if (!seen_root_) {
    Warn(DiagCode::kAsfMissingSection, internal::AcclaimWhere(file_, 1, 1, 0),
         "no :root section; using order TX TY TZ RX RY RZ, axis XYZ");
  }
  if (!seen_bonedata_) {
    Warn(DiagCode::kAsfMissingSection, internal::AcclaimWhere(file_, 1, 1, 0), "no :bonedata section; the skeleton is only the root");
  }
  if (doc_.bones.empty() && !seen_hierarchy_ && seen_bonedata_) {
    Warn(DiagCode::kAsfMissingSection, internal::AcclaimWhere(file_, line_no_ > 0 ? line_no_ : 1, 1, 0),
         "no :hierarchy section");
  }
  if (!doc_.bones.empty() && !seen_hierarchy_) {
    Error(DiagCode::kAsfMissingSection, internal::AcclaimWhere(file_, line_no_ > 0 ? line_no_ : 1, 1, 0),
          "no :hierarchy section for " + std::to_string(doc_.bones.size()) + " bones");
  }
  if (diag_.HasErrors()) return std::nullopt;
  Resolve();
  if (diag_.HasErrors()) return std::nullopt;
  return std::move(doc_);
}

void AsfParser::Resolve() {
  const size_t n = doc_.bones.size();
  std::vector<int32_t> parent(n, -2);
  std::vector<const SourceLocation*> set_at(n, nullptr);
  ResolveParents(parent, set_at);
  if (diag_.HasErrors()) return;
  for (size_t i = 0; i < n; ++i) {
    if (parent[i] == -2) {
      Warn(DiagCode::kAsfOrphanBone, doc_.bones[i].where,
           "bone '" + doc_.bones[i].name + "' is not in :hierarchy; attached to the root");
      parent[i] = -1;
    }
    doc_.bones[i].parent = parent[i];
  }
  CheckCyclesAndDepth(parent, set_at);
  if (diag_.HasErrors()) return;
  SortParentsFirst(parent);
}

void AsfParser::ResolveParents(std::vector<int32_t>& parent, std::vector<const SourceLocation*>& set_at) {
  for (size_t l = 0; l < doc_.hierarchy.size(); ++l) {
    const AsfHierarchyLine& h = doc_.hierarchy[l];
    const HierRef& ref = hier_refs_[l];
    int32_t p = -1;
    if (!EqualsNoCase(h.parent, "root")) {
      auto it = by_name_.find(h.parent);
      if (it == by_name_.end()) {
        Error(DiagCode::kAsfUnknownBone, ref.parent, "hierarchy names unknown bone '" + h.parent + "'");
        continue;
      }
      p = it->second;
    }
    for (size_t c = 0; c < h.children.size(); ++c) {
      const std::string& child = h.children[c];
      if (EqualsNoCase(child, "root")) {
        Error(DiagCode::kAsfHierarchyCycle, ref.children[c], "'root' cannot be the child of '" + h.parent + "'");
        continue;
      }
      auto it = by_name_.find(child);
      if (it == by_name_.end()) {
        Error(DiagCode::kAsfUnknownBone, ref.children[c], "hierarchy names unknown bone '" + child + "'");
        continue;
      }
      const int32_t ci = it->second;
      if (ci == p) {
        Error(DiagCode::kAsfHierarchyCycle, ref.children[c], "bone '" + child + "' is listed as its own parent");
        continue;
      }
      if (parent[static_cast<size_t>(ci)] != -2) {
        Error(DiagCode::kAsfMultipleParents, ref.children[c],
              "bone '" + child + "' already has a parent (line " + std::to_string(set_at[static_cast<size_t>(ci)]->line) + ")");
        continue;
      }
      parent[static_cast<size_t>(ci)] = p;
      set_at[static_cast<size_t>(ci)] = &ref.children[c];
    }
  }
}

void AsfParser::CheckCyclesAndDepth(const std::vector<int32_t>& parent, const std::vector<const SourceLocation*>& set_at) {
  const size_t n = doc_.bones.size();
  // Cycles and depth, without recursion: walk each chain once (0 new, 1 on the walk, 2 done).
  std::vector<uint8_t> state(n, 0);
  std::vector<uint32_t> depth(n, 0);
  std::vector<int32_t> path;
  bool depth_reported = false;
  for (size_t i = 0; i < n; ++i) {
    if (state[i] != 0) continue;
    path.clear();
    int32_t x = static_cast<int32_t>(i);
    while (x >= 0 && state[static_cast<size_t>(x)] == 0) {
      state[static_cast<size_t>(x)] = 1;
      path.push_back(x);
      x = parent[static_cast<size_t>(x)];
    }
    if (x >= 0 && state[static_cast<size_t>(x)] == 1) {
      const SourceLocation& w = set_at[static_cast<size_t>(x)] ? *set_at[static_cast<size_t>(x)] : doc_.bones[static_cast<size_t>(x)].where;
      Error(DiagCode::kAsfHierarchyCycle, w, "bone '" + doc_.bones[static_cast<size_t>(x)].name + "' is part of a cycle in :hierarchy");
      for (int32_t b : path) state[static_cast<size_t>(b)] = 2;
      continue;
    }
    uint32_t d = x < 0 ? 0 : depth[static_cast<size_t>(x)];
    for (size_t k = path.size(); k-- > 0;) {
      depth[static_cast<size_t>(path[k])] = ++d;
      state[static_cast<size_t>(path[k])] = 2;
    }
    if (d > options_.limits.max_depth && !depth_reported) {
      Error(DiagCode::kLimitExceeded, doc_.bones[i].where,
            "hierarchy depth " + std::to_string(d) + " exceeds the limit of " + std::to_string(options_.limits.max_depth));
      depth_reported = true;
    }
  }
}

void AsfParser::SortParentsFirst(const std::vector<int32_t>& parent) {
  const size_t n = doc_.bones.size();
  // Parents before children, :bonedata order where it already is.
  std::vector<std::vector<int32_t>> waiting(n);
  std::vector<uint8_t> placed(n, 0);
  std::vector<int32_t> stack;
  doc_.canonical_order.clear();
  doc_.canonical_order.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const int32_t p = parent[i];
    if (p >= 0 && !placed[static_cast<size_t>(p)]) {
      waiting[static_cast<size_t>(p)].push_back(static_cast<int32_t>(i));
      continue;
    }
    stack.assign(1, static_cast<int32_t>(i));
    while (!stack.empty()) {
      const int32_t b = stack.back();
      stack.pop_back();
      placed[static_cast<size_t>(b)] = 1;
      doc_.canonical_order.push_back(b);
      auto& w = waiting[static_cast<size_t>(b)];
      for (size_t k = w.size(); k-- > 0;) stack.push_back(w[k]);
      w.clear();
    }
  }
}

}  // namespace

ParseResult<AsfDocument> ParseAsf(std::string_view text, std::string_view file_name, const AsfAmcParseOptions& options) {
  ParseResult<AsfDocument> result;
  if (text.size() > options.limits.max_bytes) {
    result.diagnostics.Error(DiagCode::kLimitExceeded, internal::AcclaimWhere(file_name, 0, 0, 0),
                             "input exceeds the byte limit");
    return result;
  }
  AsfParser parser(text, file_name, options, result.diagnostics);
  auto doc = parser.Run();
  if (options.strict) result.diagnostics.PromoteWarnings();
  if (doc && !result.diagnostics.HasErrors()) result.value = std::move(*doc);
  return result;
}

}  // namespace mocap::formats
