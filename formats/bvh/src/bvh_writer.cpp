// SPDX-License-Identifier: MIT
// BVH writer: tab indentation, shortest round-trip doubles (std::to_chars, locale-independent),
// LF line endings. Deterministic: identical documents give identical bytes.
#include <algorithm>
#include <charconv>
#include <string>

#include "mocap/base/progress.h"
#include "mocap/formats/bvh.h"

namespace mocap::formats {
namespace {

void AppendDouble(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void Indent(std::string& out, size_t depth) { out.append(depth, '\t'); }

void AppendOffset(std::string& out, size_t depth, const std::array<double, 3>& offset) {
  Indent(out, depth);
  out += "OFFSET";
  for (double v : offset) {
    out += ' ';
    AppendDouble(out, v);
  }
  out += '\n';
}

// "ROOT/JOINT name {", the OFFSET and the CHANNELS line of a joint at `depth`.
void AppendJointHead(std::string& out, size_t depth, const BvhDocument::Joint& joint) {
  Indent(out, depth);
  out += depth == 0 ? "ROOT " : "JOINT ";
  out += joint.name;
  out += '\n';
  Indent(out, depth);
  out += "{\n";
  AppendOffset(out, depth + 1, joint.offset);
  if (joint.channels.empty()) return;
  Indent(out, depth + 1);
  out += "CHANNELS ";
  out += std::to_string(joint.channels.size());
  for (BvhChannel c : joint.channels) {
    out += ' ';
    out += BvhChannelName(c);
  }
  out += '\n';
}

// The End Sites of a joint whose block is at `depth` + 1, then the block's "}".
void AppendJointTail(std::string& out, size_t depth, const BvhDocument::Joint& joint) {
  for (const BvhDocument::EndSite& site : joint.end_sites) {
    Indent(out, depth + 1);
    out += "End Site\n";
    Indent(out, depth + 1);
    out += "{\n";
    AppendOffset(out, depth + 2, site.offset);
    Indent(out, depth + 1);
    out += "}\n";
  }
  Indent(out, depth);
  out += "}\n";
}

// Writes the joints nested depth-first (pre-order, the file order); returns that order.
std::vector<size_t> AppendHierarchy(std::string& out, const BvhDocument& doc) {
  const size_t joint_count = doc.joints.size();
  std::vector<std::vector<size_t>> children(joint_count);
  std::vector<size_t> roots;
  for (size_t j = 0; j < joint_count; ++j) {
    const int32_t p = doc.joints[j].parent;
    if (p >= 0 && static_cast<size_t>(p) < j) {
      children[static_cast<size_t>(p)].push_back(j);
    } else {
      roots.push_back(j);
    }
  }
  std::vector<size_t> order;
  order.reserve(joint_count);
  struct Item {
    size_t joint;
    bool close;
  };
  std::vector<Item> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, false});
  size_t depth = 0;
  while (!stack.empty()) {
    const Item item = stack.back();
    stack.pop_back();
    const BvhDocument::Joint& joint = doc.joints[item.joint];
    if (item.close) {
      --depth;
      AppendJointTail(out, depth, joint);
      continue;
    }
    order.push_back(item.joint);
    AppendJointHead(out, depth, joint);
    ++depth;
    stack.push_back({item.joint, true});
    const auto& c = children[item.joint];
    for (auto it = c.rbegin(); it != c.rend(); ++it) stack.push_back({*it, false});
  }
  return order;
}

// The motion rows, each joint's value columns in the written joint `order` (identity for
// documents from ParseBvh).
void AppendMotionRows(std::string& out, const BvhDocument& doc, const std::vector<size_t>& order) {
  struct Span {
    size_t first, count;
  };
  std::vector<Span> columns;
  bool contiguous = true;
  size_t next = 0;
  for (size_t j : order) {
    const BvhDocument::Joint& joint = doc.joints[j];
    columns.push_back({joint.first_channel, joint.channels.size()});
    contiguous &= joint.first_channel == next;
    next = joint.first_channel + joint.channels.size();
  }
  const size_t cc = doc.channel_count;
  contiguous &= next == cc;
  const int64_t rows = std::min<int64_t>(doc.frame_count, cc ? static_cast<int64_t>(doc.motion.size() / cc) : 0);
  ProgressStage progress("writing", rows);
  for (int64_t f = 0; f < rows; ++f) {
    progress.Update(f);
    const double* row = doc.motion.data() + static_cast<size_t>(f) * cc;
    bool first = true;
    auto emit = [&](double v) {
      if (!first) out += ' ';
      first = false;
      AppendDouble(out, v);
    };
    if (contiguous) {
      for (size_t k = 0; k < cc; ++k) emit(row[k]);
    } else {
      for (const Span& s : columns) {
        for (size_t k = 0; k < s.count; ++k) emit(s.first + k < cc ? row[s.first + k] : 0.0);
      }
    }
    out += '\n';
  }
}

}  // namespace

std::string WriteBvh(const BvhDocument& doc) {
  std::string out;
  out.reserve(256 + doc.joints.size() * 96 + doc.motion.size() * 10);
  out += "HIERARCHY\n";
  const std::vector<size_t> order = AppendHierarchy(out, doc);
  out += "MOTION\nFrames: ";
  out += std::to_string(doc.frame_count);
  out += "\nFrame Time: ";
  if (!doc.frame_time_text.empty()) {
    out += doc.frame_time_text;
  } else {
    AppendDouble(out, doc.frame_time_s);
  }
  out += '\n';
  AppendMotionRows(out, doc, order);
  return out;
}

void KeepFrames(BvhDocument& document, int64_t first, int64_t last) {
  first = std::clamp<int64_t>(first, 0, document.frame_count);
  last = std::clamp<int64_t>(last, first, document.frame_count);
  const size_t cc = document.channel_count;
  const auto begin = document.motion.begin();
  document.motion.erase(begin + static_cast<std::ptrdiff_t>(static_cast<size_t>(last) * cc), document.motion.end());
  document.motion.erase(document.motion.begin(), document.motion.begin() + static_cast<std::ptrdiff_t>(static_cast<size_t>(first) * cc));
  document.frame_count = last - first;
  document.declared_frames = document.frame_count;
}

}  // namespace mocap::formats
