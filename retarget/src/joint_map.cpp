// SPDX-License-Identifier: MIT
#include "mocap/retarget/joint_map.h"

#include "mocap/base/json_document.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <set>

#include "presets.h"

namespace mocap::retarget {
namespace {

using R = Role;

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Removes a namespace prefix: everything up to the last ':' or '|'.
std::string_view StripNamespace(std::string_view name) {
  const size_t at = name.find_last_of(":|");
  return at == std::string_view::npos ? name : name.substr(at + 1);
}

// The namespace prefix shared by most joints ("mixamorig:"), or "".
std::string CommonPrefix(const Skeleton& skeleton) {
  std::map<std::string, int> counts;
  for (const std::string& n : skeleton.names) {
    const size_t at = n.find_last_of(":|");
    if (at != std::string::npos) ++counts[n.substr(0, at + 1)];
  }
  std::string best;
  int best_count = 0;
  for (const auto& [prefix, count] : counts) {
    if (count > best_count) best = prefix, best_count = count;
  }
  return 2 * best_count >= skeleton.joint_count() ? best : std::string();
}

// Words that may follow a one-letter side prefix ("lfemur", "rhumerus", "LThumb").
constexpr std::string_view kSideWords[] = {"femur", "tibia", "foot", "toes", "toe", "humerus", "radius", "wrist",
                                           "hand", "clavicle", "hipjoint", "fingers", "finger", "thumb", "shoulder",
                                           "arm", "leg", "upleg", "forearm", "collar", "thigh", "calf", "shin",
                                           "elbow", "knee", "ankle", "index", "middle", "ring", "pinky"};

struct NameInfo {
  Side side = Side::kCenter;
  std::vector<std::string> tokens;  // lower case, side tokens removed
  std::string key;                  // tokens concatenated
};

NameInfo Analyze(std::string_view raw) {
  const std::string_view name = StripNamespace(raw);
  // Split at non-alphanumerics, lower->upper case changes and letter/digit changes.
  std::vector<std::string> parts;
  std::string cur;
  auto flush = [&] {
    if (!cur.empty()) parts.push_back(Lower(cur)), cur.clear();
  };
  for (size_t i = 0; i < name.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(name[i]);
    if (!std::isalnum(c)) {
      flush();
      continue;
    }
    if (!cur.empty()) {
      const unsigned char p = static_cast<unsigned char>(cur.back());
      const bool boundary = (std::islower(p) && std::isupper(c)) || (std::isdigit(p) != 0) != (std::isdigit(c) != 0);
      if (boundary) flush();
    }
    cur.push_back(static_cast<char>(c));
  }
  flush();
  NameInfo info;
  for (size_t i = 0; i < parts.size(); ++i) {
    std::string t = parts[i];
    if (info.side == Side::kCenter) {
      if (t == "left" || t == "l") {
        info.side = Side::kLeft;
        continue;
      }
      if (t == "right" || t == "r") {
        info.side = Side::kRight;
        continue;
      }
      if (t.starts_with("left") && t.size() > 4) {
        info.side = Side::kLeft;
        t = t.substr(4);
      } else if (t.starts_with("right") && t.size() > 5) {
        info.side = Side::kRight;
        t = t.substr(5);
      } else if (i == 0 && t.size() > 1 && (t[0] == 'l' || t[0] == 'r')) {
        const std::string rest = t.substr(1);
        for (std::string_view w : kSideWords) {
          if (rest.starts_with(w)) {
            info.side = t[0] == 'l' ? Side::kLeft : Side::kRight;
            t = rest;
            break;
          }
        }
      }
    }
    info.tokens.push_back(t);
  }
  for (const std::string& t : info.tokens) info.key += t;
  return info;
}

using Words = std::vector<std::string_view>;

bool Contains(const std::string& s, const Words& words) {
  for (std::string_view w : words) {
    if (s.find(w) != std::string::npos) return true;
  }
  return false;
}

bool IsAncestor(const Skeleton& s, int32_t ancestor, int32_t joint) {
  for (int32_t j = joint; j >= 0; j = s.parents[static_cast<size_t>(j)]) {
    if (j == ancestor) return true;
  }
  return false;
}

int32_t LowestCommonAncestor(const Skeleton& s, int32_t a, int32_t b) {
  for (int32_t x = a; x >= 0; x = s.parents[static_cast<size_t>(x)]) {
    if (IsAncestor(s, x, b)) return x;
  }
  return -1;
}

// Predicates on a joint's analysed name.
auto KeyIs(Words words) {
  return [words](const NameInfo& ni) {
    for (std::string_view w : words) {
      if (ni.key == w) return true;
    }
    return false;
  };
}
auto KeyHas(Words words, Words not_words = {}) {
  return [words, not_words](const NameInfo& ni) {
    return Contains(ni.key, words) && !(!not_words.empty() && Contains(ni.key, not_words));
  };
}

const Words kFingerWords = {"thumb", "index", "middle", "ring", "pinky", "little", "finger", "carpal"};

// Automatic matching: fills roles still empty in a characterization, each joint used once.
class AutoMatcher {
 public:
  AutoMatcher(const Skeleton& s, Characterization& c) : s_(s), c_(c), n_(s.joint_count()) {
    info_.resize(static_cast<size_t>(n_));
    for (int32_t j = 0; j < n_; ++j) info_[static_cast<size_t>(j)] = Analyze(s.names[static_cast<size_t>(j)]);
    used_.assign(static_cast<size_t>(n_), 0);
    for (int r = 0; r < kRoleCount; ++r) {
      if (c.joint[static_cast<size_t>(r)] >= 0) used_[static_cast<size_t>(c.joint[static_cast<size_t>(r)])] = 1;
    }
  }

  void Run() {
    for (Side side : {Side::kLeft, Side::kRight}) {
      MatchLimbs(side);
      MatchFingers(side);
    }
    MatchHead();
    MatchHips();
    MatchSpine();
  }

 private:
  void Set(Role role, int32_t j) {
    const size_t r = static_cast<size_t>(role);
    if (j < 0 || c_.joint[r] >= 0 || used_[static_cast<size_t>(j)]) return;
    c_.joint[r] = j;
    c_.how[r] = MatchSource::kAuto;
    used_[static_cast<size_t>(j)] = 1;
  }

  // First (shallowest, then earliest) unused joint on `side` satisfying `pred`.
  template <class Pred>
  int32_t Find(Side side, Pred pred, int32_t under = -1) const {
    int32_t best = -1;
    for (int32_t j = 0; j < n_; ++j) {
      const NameInfo& ni = info_[static_cast<size_t>(j)];
      if (used_[static_cast<size_t>(j)] || ni.side != side || !pred(ni)) continue;
      if (under >= 0 && !IsAncestor(s_, under, j)) continue;
      if (best < 0 || s_.Depth(j) < s_.Depth(best)) best = j;
    }
    // A helper offset joint ("__UpLeg_L" above "UpLeg_L") yields to its same-named child.
    for (bool moved = best >= 0; moved;) {
      moved = false;
      for (int32_t ch : s_.Children(best)) {
        if (!used_[static_cast<size_t>(ch)] && info_[static_cast<size_t>(ch)].key == info_[static_cast<size_t>(best)].key &&
            info_[static_cast<size_t>(ch)].side == side) {
          best = ch;
          moved = true;
          break;
        }
      }
    }
    return best;
  }

  void MatchLimbs(Side side) {
    const int o = side == Side::kLeft ? 0 : 4;
    auto role = [o](Role left_role) { return RoleAt(static_cast<int>(left_role) + o); };
    Set(role(R::kLeftShoulder), Find(side, KeyHas({"clavicle", "collar", "shoulder"})));
    Set(role(R::kLeftUpperArm), Find(side, KeyIs({"arm", "armupper"})));
    Set(role(R::kLeftUpperArm), Find(side, KeyHas({"upperarm", "uparm", "humerus"})));
    Set(role(R::kLeftLowerArm), Find(side, KeyHas({"forearm", "lowerarm", "loarm", "radius", "elbow", "ulna"})));
    Set(role(R::kLeftHand), Find(side, KeyHas({"hand", "wrist"}, kFingerWords)));
    Set(role(R::kLeftUpperLeg), Find(side, KeyHas({"upleg", "upperleg", "thigh", "femur"})));
    Set(role(R::kLeftLowerLeg), Find(side, KeyIs({"leg", "leglower"})));
    Set(role(R::kLeftLowerLeg), Find(side, KeyHas({"lowerleg", "loleg", "calf", "shin", "tibia", "knee"})));
    Set(role(R::kLeftFoot), Find(side, KeyHas({"foot", "ankle"}, {"toe"})));
    Set(role(R::kLeftToes), Find(side, KeyHas({"toe", "ball"}, {"end", "nub", "site"})));
    MatchChain(side, "arm", {role(R::kLeftUpperArm), role(R::kLeftLowerArm), role(R::kLeftHand)});
    MatchChain(side, "leg", {role(R::kLeftUpperLeg), role(R::kLeftLowerLeg), role(R::kLeftFoot), role(R::kLeftToes)});
  }

  // Numbered chains ("arm_joint_L_1", "leg_joint_L_3"): the limb word's joints in depth order.
  void MatchChain(Side side, std::string_view word, std::vector<Role> roles) {
    std::vector<int32_t> joints;
    for (int32_t j = 0; j < n_; ++j) {
      const NameInfo& ni = info_[static_cast<size_t>(j)];
      if (ni.side == side && ni.key.find(word) != std::string::npos && !Contains(ni.key, kFingerWords)) {
        joints.push_back(j);
      }
    }
    std::stable_sort(joints.begin(), joints.end(), [&](int32_t a, int32_t b) { return s_.Depth(a) < s_.Depth(b); });
    size_t k = 0;
    for (Role r : roles) {
      if (k >= joints.size()) break;
      const int32_t j = joints[k];
      if (c_.joint[static_cast<size_t>(r)] == j) {
        ++k;
        continue;
      }
      if (c_.joint[static_cast<size_t>(r)] >= 0) continue;
      if (k > 0 && !IsAncestor(s_, joints[k - 1], j)) break;
      Set(r, j);
      ++k;
    }
  }

  // Fingers: "<name><n>" (thumb1, index2) or "finger<k><n>" (MakeHuman finger2-1).
  void MatchFingers(Side side) {
    constexpr std::string_view kFingers[5][2] = {{"thumb", "1"}, {"index", "2"}, {"middle", "3"}, {"ring", "4"},
                                                 {"pinky", "5"}};
    for (int f = 0; f < 5; ++f) {
      for (int k = 0; k < 3; ++k) {
        const std::string seg = std::to_string(k + 1);
        const Role r = RoleAt(kFirstFingerRole + (side == Side::kLeft ? 0 : 15) + f * 3 + k);
        Set(r, Find(side, [&](const NameInfo& ni) {
              const auto& t = ni.tokens;
              if (t.size() >= 2 && t[t.size() - 1] == seg &&
                  (t[t.size() - 2].ends_with(kFingers[f][0]) || (f == 4 && t[t.size() - 2].ends_with("little")))) {
                return true;
              }
              return t.size() >= 3 && t[t.size() - 3] == "finger" && t[t.size() - 2] == kFingers[f][1] &&
                     t[t.size() - 1] == seg;
            }));
      }
    }
  }

  void MatchHead() {
    Set(R::kNeck, Find(Side::kCenter, KeyHas({"neck"})));
    Set(R::kHead, Find(Side::kCenter, KeyHas({"head"}, {"top", "end", "nub", "site"})));
    if (c_.Has(R::kNeck) && !c_.Has(R::kHead)) {
      Set(R::kHead, Find(Side::kCenter, KeyHas({"neck"}), c_[R::kNeck]));
    }
  }

  // Neck, else head, else -1: the top of the spine chain.
  int32_t SpineTop() const { return c_.Has(R::kNeck) ? c_[R::kNeck] : (c_.Has(R::kHead) ? c_[R::kHead] : -1); }

  // Hips: the lowest common ancestor of both upper legs and the head when those are known.
  void MatchHips() {
    if (c_.Has(R::kHips)) return;
    int32_t lca = -1;
    if (c_.Has(R::kLeftUpperLeg) && c_.Has(R::kRightUpperLeg)) {
      lca = LowestCommonAncestor(s_, c_[R::kLeftUpperLeg], c_[R::kRightUpperLeg]);
      const int32_t top = SpineTop();
      if (lca >= 0 && top >= 0) lca = LowestCommonAncestor(s_, lca, top);
    }
    if (lca >= 0 && !used_[static_cast<size_t>(lca)]) {
      Set(R::kHips, lca);
    } else {
      Set(R::kHips, Find(Side::kCenter, KeyIs({"hips", "pelvis", "hip"})));
      Set(R::kHips, Find(Side::kCenter, KeyIs({"root"})));
    }
  }

  // Spine chain: the joints strictly between hips and neck.
  void MatchSpine() {
    const int32_t top = SpineTop();
    if (!c_.Has(R::kHips) || top < 0 || !IsAncestor(s_, c_[R::kHips], top)) return;
    std::vector<int32_t> path;
    for (int32_t j = s_.parents[static_cast<size_t>(top)]; j >= 0 && j != c_[R::kHips]; j = s_.parents[static_cast<size_t>(j)]) {
      path.push_back(j);
    }
    std::reverse(path.begin(), path.end());
    for (int32_t j : path) {
      const std::string& key = info_[static_cast<size_t>(j)].key;
      if (key.find("upperchest") != std::string::npos) Set(R::kUpperChest, j);
      else if (Contains(key, {"chest", "thorax"})) Set(R::kChest, j);
    }
    std::vector<int32_t> free;
    for (int32_t j : path) {
      if (!used_[static_cast<size_t>(j)]) free.push_back(j);
    }
    if (!free.empty()) Set(R::kSpine, free.front());
    if (free.size() >= 2) Set(R::kChest, free[free.size() >= 3 ? free.size() - 2 : 1]);
    if (free.size() >= 3) Set(R::kUpperChest, free.back());
  }

  const Skeleton& s_;
  Characterization& c_;
  const int32_t n_;
  std::vector<NameInfo> info_;
  std::vector<uint8_t> used_;
};

void AutoMatch(const Skeleton& s, Characterization& c) { AutoMatcher(s, c).Run(); }

}  // namespace

const char* MatchSourceName(MatchSource source) {
  switch (source) {
    case MatchSource::kNone: return "none";
    case MatchSource::kPreset: return "preset";
    case MatchSource::kAuto: return "auto";
    case MatchSource::kUser: return "user";
    case MatchSource::kName: return "name";
  }
  return "none";
}

std::vector<std::string> PresetNames() {
  std::vector<std::string> out;
  for (const auto& p : internal::Presets()) out.push_back(p.name);
  return out;
}

Characterization Characterize(const Skeleton& skeleton, const RoleOverrides& overrides,
                              const CharacterizeOptions& options, std::vector<std::string>* unknown) {
  Characterization c;
  c.prefix = CommonPrefix(skeleton);
  std::map<std::string, int32_t, std::less<>> by_name;  // stripped name -> joint
  for (int32_t j = 0; j < skeleton.joint_count(); ++j) {
    const std::string& n = skeleton.names[static_cast<size_t>(j)];
    by_name.emplace(n, j);
    if (!c.prefix.empty() && n.starts_with(c.prefix)) by_name.emplace(n.substr(c.prefix.size()), j);
  }
  if (options.use_presets) {
    const internal::Preset* best = nullptr;
    size_t best_found = 0;
    for (const auto& p : internal::Presets()) {
      size_t found = 0;
      for (const auto& [role, name] : p.roles) found += by_name.count(name);
      // A preset fits when it names at least 80% of its roles here.
      if (found * 5 >= p.roles.size() * 4 && found > best_found) best = &p, best_found = found;
    }
    if (best) {
      c.preset = best->name;
      for (const auto& [role, name] : best->roles) {
        if (auto it = by_name.find(name); it != by_name.end()) {
          c.joint[static_cast<size_t>(role)] = it->second;
          c.how[static_cast<size_t>(role)] = MatchSource::kPreset;
        }
      }
    }
  }
  // User overrides are applied before auto so auto never takes a joint the user assigned.
  for (const auto& [role, name] : overrides) {
    const size_t r = static_cast<size_t>(role);
    if (!name) {
      c.joint[r] = -1;
      c.how[r] = MatchSource::kUser;
      continue;
    }
    auto it = by_name.find(*name);
    if (it == by_name.end()) {
      if (unknown) unknown->push_back(*name);
      continue;
    }
    for (int k = 0; k < kRoleCount; ++k) {  // a joint plays one role
      if (c.joint[static_cast<size_t>(k)] == it->second) c.joint[static_cast<size_t>(k)] = -1, c.how[static_cast<size_t>(k)] = MatchSource::kNone;
    }
    c.joint[r] = it->second;
    c.how[r] = MatchSource::kUser;
  }
  if (options.use_auto) {
    // Roles the user cleared stay cleared.
    std::vector<size_t> cleared;
    for (size_t r = 0; r < static_cast<size_t>(kRoleCount); ++r) {
      if (c.how[r] == MatchSource::kUser && c.joint[r] < 0) cleared.push_back(r), c.joint[r] = -2;
    }
    AutoMatch(skeleton, c);
    for (size_t r : cleared) c.joint[r] = -1;
  }
  return c;
}

namespace {

// The members of one section ("source", "target", "joints", "joint_map"): name -> string | null.
bool ReadNameSection(const JsonDocument& section, const std::string& pointer, MapError& error,
                     std::vector<std::pair<std::string, std::optional<std::string>>>& out) {
  if (!section.is_object()) {
    error.json_pointer = pointer;
    error.message = "'" + pointer.substr(1) + "' must be an object";
    return false;
  }
  for (auto e = section.begin(); e != section.end(); ++e) {
    std::optional<std::string> value;
    if (e->is_string()) {
      value = e->get<std::string>();
    } else if (!e->is_null()) {
      error.json_pointer = JsonPointerAppend(pointer, e.key());
      error.message = "expected a joint name (string) or null";
      return false;
    }
    out.emplace_back(e.key(), std::move(value));
  }
  return true;
}

std::optional<JsonDocument> ParseMapDocument(std::string_view json_text, MapError& error) {
  Diagnostics local;
  std::optional<JsonDocument> doc = ParseJsonObject(json_text, "", DiagCode::kRetargetMapping, local);
  if (!doc) {
    const Diagnostic& e = local.items().front();
    error.json_pointer = e.where.json_pointer;
    error.byte_offset = e.where.byte_offset;
    error.syntax = e.where.has_byte_offset;
    error.line = e.where.line;
    error.column = e.where.column;
    error.message = e.message;
  }
  return doc;
}

}  // namespace

std::optional<UserMap> ParseUserMap(std::string_view json_text, MapError& error) {
  error = MapError{};
  const std::optional<JsonDocument> doc = ParseMapDocument(json_text, error);
  if (!doc) return std::nullopt;
  UserMap map;
  for (auto it = doc->begin(); it != doc->end(); ++it) {
    const std::string& key = it.key();
    const std::string ptr = JsonPointerAppend("", key);
    if (key != "source" && key != "target" && key != "joints") {
      error.json_pointer = ptr;
      error.message = "unknown member '" + key + "' (expected source, target, joints)";
      return std::nullopt;
    }
    std::vector<std::pair<std::string, std::optional<std::string>>> entries;
    if (!ReadNameSection(*it, ptr, error, entries)) return std::nullopt;
    if (key == "joints") {
      map.joints = std::move(entries);
      continue;
    }
    for (auto& [name, value] : entries) {
      const std::optional<Role> role = RoleFromName(name);
      if (!role) {
        error.json_pointer = JsonPointerAppend(ptr, name);
        error.message = "unknown role '" + name + "'";
        return std::nullopt;
      }
      (key == "source" ? map.source_roles : map.target_roles).emplace_back(*role, std::move(value));
    }
  }
  return map;
}

namespace {

void ReportMapError(const MapError& error, const std::string& file_name, Diagnostics& diagnostics) {
  SourceLocation where = SourceLocation::Json(file_name, error.json_pointer);
  if (error.syntax) {
    where = SourceLocation::Text(file_name, error.line, error.column);
    where.byte_offset = error.byte_offset;
    where.has_byte_offset = true;
  }
  diagnostics.Error(DiagCode::kRetargetMapping, where, error.message);
}

}  // namespace

std::optional<UserMap> ParseUserMap(std::string_view json_text, const std::string& file_name, Diagnostics& diagnostics) {
  MapError error;
  std::optional<UserMap> map = ParseUserMap(json_text, error);
  if (!map) ReportMapError(error, file_name, diagnostics);
  return map;
}

std::optional<std::vector<std::pair<std::string, std::string>>> ParseNamePairs(std::string_view json_text,
                                                                              const std::string& file_name,
                                                                              Diagnostics& diagnostics) {
  MapError error;
  const std::optional<JsonDocument> doc = ParseMapDocument(json_text, error);
  std::vector<std::pair<std::string, std::optional<std::string>>> entries;
  std::string pointer;
  if (doc) {
    // A retarget map: its "joints"; a pair list under "joint_map"; else the object itself.
    const bool user_map = doc->contains("joints") || doc->contains("source") || doc->contains("target");
    const char* section = user_map ? "joints" : doc->contains("joint_map") ? "joint_map" : nullptr;
    if (user_map && !ParseUserMap(json_text, error)) {
      ReportMapError(error, file_name, diagnostics);
      return std::nullopt;
    }
    if (user_map && (doc->contains("source") || doc->contains("target"))) {
      diagnostics.Warning(DiagCode::kRetargetMapping, SourceLocation::Json(file_name, doc->contains("source") ? "/source" : "/target"),
                          "roles are not used here: only the \"joints\" pairs match joints by name");
    }
    pointer = section ? JsonPointerAppend("", section) : "";
    static const JsonDocument kNone = JsonDocument::object();
    const JsonDocument& pairs = section ? (doc->contains(section) ? (*doc)[section] : kNone) : *doc;
    if (ReadNameSection(pairs, pointer, error, entries)) {
      std::vector<std::pair<std::string, std::string>> out;
      for (auto& [a, b] : entries) {
        if (!b) {
          error.json_pointer = JsonPointerAppend(pointer, a);
          error.message = "a joint pair needs the name in B (a string), not null";
          ReportMapError(error, file_name, diagnostics);
          return std::nullopt;
        }
        out.emplace_back(a, std::move(*b));
      }
      return out;
    }
  }
  ReportMapError(error, file_name, diagnostics);
  return std::nullopt;
}

JointMap BuildJointMap(const Skeleton& source, const Skeleton& target, const JointMapOptions& options) {
  JointMap m;
  static const UserMap kEmpty;
  const UserMap& user = options.user ? *options.user : kEmpty;
  m.source = Characterize(source, user.source_roles, options.characterize, &m.unknown_names);
  m.target = Characterize(target, user.target_roles, options.characterize, &m.unknown_names);
  std::vector<int32_t> src_used(static_cast<size_t>(source.joint_count()), -1);
  std::vector<int32_t> tgt_used(static_cast<size_t>(target.joint_count()), -1);
  auto add = [&](JointPair p) {
    if (src_used[static_cast<size_t>(p.source)] >= 0 || tgt_used[static_cast<size_t>(p.target)] >= 0) return;
    src_used[static_cast<size_t>(p.source)] = p.target;
    tgt_used[static_cast<size_t>(p.target)] = p.source;
    m.pairs.push_back(p);
  };
  // User joint pairs first: they override role and name pairs.
  std::set<int32_t> dropped_sources;
  auto find_stripped = [](const Skeleton& s, const std::string& prefix, const std::string& name) -> int32_t {
    if (auto j = s.FindJoint(name)) return *j;
    if (!prefix.empty()) {
      if (auto j = s.FindJoint(prefix + name)) return *j;
    }
    return -1;
  };
  for (const auto& [sname, tname] : user.joints) {
    const int32_t sj = find_stripped(source, m.source.prefix, sname);
    if (sj < 0) {
      m.unknown_names.push_back(sname);
      continue;
    }
    if (!tname) {
      dropped_sources.insert(sj);
      continue;
    }
    const int32_t tj = find_stripped(target, m.target.prefix, *tname);
    if (tj < 0) {
      m.unknown_names.push_back(*tname);
      continue;
    }
    JointPair p{sj, tj, std::nullopt, MatchSource::kUser, MatchSource::kUser};
    for (int r = 0; r < kRoleCount; ++r) {
      if (m.target.joint[static_cast<size_t>(r)] == tj) p.role = RoleAt(r);
    }
    add(p);
  }
  for (int r = 0; r < kRoleCount; ++r) {
    const int32_t sj = m.source.joint[static_cast<size_t>(r)], tj = m.target.joint[static_cast<size_t>(r)];
    if (sj < 0 || tj < 0 || dropped_sources.count(sj)) continue;
    add(JointPair{sj, tj, RoleAt(r), m.source.how[static_cast<size_t>(r)], m.target.how[static_cast<size_t>(r)]});
  }
  if (options.match_names) {
    std::map<std::string, int32_t, std::less<>> src_names;
    for (int32_t j = 0; j < source.joint_count(); ++j) {
      src_names.emplace(std::string(StripNamespace(source.names[static_cast<size_t>(j)])), j);
    }
    for (int32_t tj = 0; tj < target.joint_count(); ++tj) {
      auto it = src_names.find(StripNamespace(target.names[static_cast<size_t>(tj)]));
      if (it == src_names.end() || dropped_sources.count(it->second)) continue;
      add(JointPair{it->second, tj, std::nullopt, MatchSource::kName, MatchSource::kName});
    }
  }
  std::sort(m.pairs.begin(), m.pairs.end(), [](const JointPair& a, const JointPair& b) { return a.target < b.target; });
  m.pair_of_target.assign(static_cast<size_t>(target.joint_count()), -1);
  for (size_t k = 0; k < m.pairs.size(); ++k) m.pair_of_target[static_cast<size_t>(m.pairs[k].target)] = static_cast<int32_t>(k);
  for (int32_t j = 0; j < source.joint_count(); ++j) {
    if (src_used[static_cast<size_t>(j)] < 0) m.unmapped_source.push_back(j);
  }
  for (int32_t j = 0; j < target.joint_count(); ++j) {
    if (tgt_used[static_cast<size_t>(j)] < 0) m.unmapped_target.push_back(j);
  }
  return m;
}

Diagnostics MapDiagnostics(const JointMap& map) {
  Diagnostics d;
  for (const std::string& name : map.unknown_names) {
    d.Warning(DiagCode::kRetargetMapping, {}, "map names unknown joint '" + name + "'");
  }
  if (map.pairs.empty()) d.Error(DiagCode::kRetargetMapping, {}, "no joint of the target could be mapped");
  return d;
}

std::string MappingReportJson(const JointMap& map, const Skeleton& source, const Skeleton& target) {
  using nlohmann::json;
  auto name = [](const Skeleton& s, int32_t j) { return j >= 0 ? json(s.names[static_cast<size_t>(j)]) : json(nullptr); };
  json doc;
  doc["source_preset"] = map.source.preset.empty() ? json(nullptr) : json(map.source.preset);
  doc["target_preset"] = map.target.preset.empty() ? json(nullptr) : json(map.target.preset);
  json roles = json::array();
  for (int r = 0; r < kRoleCount; ++r) {
    const size_t k = static_cast<size_t>(r);
    if (map.source.joint[k] < 0 && map.target.joint[k] < 0) continue;
    const int32_t tj = map.target.joint[k];
    const bool paired = tj >= 0 && map.pair_of_target[static_cast<size_t>(tj)] >= 0 &&
                        map.pairs[static_cast<size_t>(map.pair_of_target[static_cast<size_t>(tj)])].source == map.source.joint[k];
    roles.push_back({{"role", std::string(RoleName(RoleAt(r)))},
                     {"source", name(source, map.source.joint[k])},
                     {"source_how", MatchSourceName(map.source.how[k])},
                     {"target", name(target, tj)},
                     {"target_how", MatchSourceName(map.target.how[k])},
                     {"mapped", paired}});
  }
  doc["roles"] = roles;
  json extra = json::array();
  for (const JointPair& p : map.pairs) {
    if (p.role && p.source_how != MatchSource::kUser) continue;
    extra.push_back({{"source", name(source, p.source)}, {"target", name(target, p.target)},
                     {"how", MatchSourceName(p.target_how)}});
  }
  doc["joint_pairs"] = extra;
  json us = json::array(), ut = json::array();
  for (int32_t j : map.unmapped_source) us.push_back(source.names[static_cast<size_t>(j)]);
  for (int32_t j : map.unmapped_target) ut.push_back(target.names[static_cast<size_t>(j)]);
  doc["unmapped_source"] = us;
  doc["unmapped_target"] = ut;
  doc["unknown_names"] = map.unknown_names;
  doc["mapped_pairs"] = map.pairs.size();
  return doc.dump(2);
}

}  // namespace mocap::retarget
