// SPDX-License-Identifier: MIT
// ASF and AMC writers: document -> text, byte-identical for identical documents.
#include <string>

#include "asf_amc_text.h"
#include "mocap/formats/asf_amc.h"

namespace mocap::formats {
namespace {

using internal::AppendDouble;

void AppendTriple(std::string& out, const std::array<double, 3>& v) {
  for (int i = 0; i < 3; ++i) {
    if (i) out += ' ';
    AppendDouble(out, v[static_cast<size_t>(i)]);
  }
}

std::string Upper(const char* s) {
  std::string out(s);
  for (char& ch : out) {
    if (ch >= 'a' && ch <= 'z') ch = static_cast<char>(ch - 'a' + 'A');
  }
  return out;
}

// `prefix`, the value and a line end.
void AppendNumberLine(std::string& out, const char* prefix, double value) {
  out += prefix;
  AppendDouble(out, value);
  out += '\n';
}

// Comments, :version, :name, :units and :documentation.
void AppendHeader(std::string& out, const AsfDocument& doc) {
  for (const std::string& c : doc.comments) out += c + '\n';
  out += ":version " + (doc.version.empty() ? std::string("1.10") : doc.version) + '\n';
  out += ":name " + (doc.name.empty() ? std::string("mocapkit") : doc.name) + '\n';
  if (doc.has_units) {
    out += ":units\n";
    if (doc.units.mass) AppendNumberLine(out, "  mass ", *doc.units.mass);
    if (doc.units.length) AppendNumberLine(out, "  length ", *doc.units.length);
    if (doc.units.angle) out += *doc.units.angle == AngleUnit::kDegrees ? "  angle deg\n" : "  angle rad\n";
    for (const auto& [key, value] : doc.units.other) out += "  " + key + (value.empty() ? "" : " " + value) + '\n';
  }
  if (!doc.documentation.empty()) {
    out += ":documentation\n";
    for (const std::string& line : doc.documentation) out += line + '\n';
  }
}

void AppendRoot(std::string& out, const AsfRoot& root) {
  out += ":root\n  order";
  for (AsfDof d : root.order) out += ' ' + Upper(AsfDofName(d));
  out += "\n  axis ";
  out += EulerOrderName(root.axis);
  out += "\n  position ";
  AppendTriple(out, root.position);
  out += "\n  orientation ";
  AppendTriple(out, root.orientation);
  out += '\n';
}

// One begin/end block of :bonedata.
void AppendBone(std::string& out, const AsfBone& b) {
  out += "  begin\n";
  if (b.id) out += "    id " + std::to_string(*b.id) + '\n';
  out += "    name " + b.name + '\n';
  out += "    direction ";
  AppendTriple(out, b.direction);
  out += "\n    length ";
  AppendDouble(out, b.length);
  out += "\n    axis ";
  AppendTriple(out, b.axis);
  out += ' ';
  out += EulerOrderName(b.axis_order);
  out += '\n';
  if (!b.dofs.empty()) {
    out += "    dof";
    for (AsfDof d : b.dofs) out += ' ' + std::string(AsfDofName(d));
    out += '\n';
  }
  for (size_t i = 0; i < b.limits.size(); ++i) {
    out += i == 0 ? "    limits (" : "           (";
    AppendDouble(out, b.limits[i].min);
    out += ' ';
    AppendDouble(out, b.limits[i].max);
    out += ")\n";
  }
  if (b.bodymass) AppendNumberLine(out, "    bodymass ", *b.bodymass);
  if (b.cofmass) AppendNumberLine(out, "    cofmass ", *b.cofmass);
  out += "  end\n";
}

// :hierarchy as written, or (without lines) from the parent indices: the root first, then
// parents in :bonedata order.
void AppendHierarchy(std::string& out, const AsfDocument& doc) {
  out += ":hierarchy\n  begin\n";
  if (!doc.hierarchy.empty()) {
    for (const AsfHierarchyLine& h : doc.hierarchy) {
      out += "    " + h.parent;
      for (const std::string& c : h.children) out += ' ' + c;
      out += '\n';
    }
  } else {
    auto line_for = [&](int32_t parent, const std::string& name) {
      std::string line;
      for (const AsfBone& b : doc.bones) {
        if (b.parent == parent) line += ' ' + b.name;
      }
      if (!line.empty()) out += "    " + name + line + '\n';
    };
    line_for(-1, "root");
    for (size_t i = 0; i < doc.bones.size(); ++i) line_for(static_cast<int32_t>(i), doc.bones[i].name);
  }
  out += "  end\n";
}

}  // namespace

std::string WriteAsf(const AsfDocument& doc) {
  std::string out;
  out.reserve(256 + doc.bones.size() * 256);
  AppendHeader(out, doc);
  AppendRoot(out, doc.root);
  out += ":bonedata\n";
  for (const AsfBone& b : doc.bones) AppendBone(out, b);
  AppendHierarchy(out, doc);
  return out;
}

std::string WriteAmc(const AmcDocument& doc) {
  std::string out;
  out.reserve(64 + doc.values.size() * 10 + static_cast<size_t>(doc.stored_frames()) * doc.tracks.size() * 12);
  for (const std::string& c : doc.comments) out += c + '\n';
  if (doc.fully_specified) out += ":FULLY-SPECIFIED\n";
  if (doc.angle_unit) out += *doc.angle_unit == AngleUnit::kDegrees ? ":DEGREES\n" : ":RADIANS\n";
  std::vector<uint32_t> order = doc.line_order;
  if (order.size() != doc.tracks.size()) {
    order.clear();
    for (uint32_t t = 0; t < doc.tracks.size(); ++t) order.push_back(t);
  }
  for (int64_t f = 0; f < doc.stored_frames(); ++f) {
    out += std::to_string(doc.frame_labels[static_cast<size_t>(f)]);
    out += '\n';
    const double* row = doc.values.data() + static_cast<size_t>(f) * doc.values_per_frame;
    for (uint32_t t : order) {
      const AmcDocument::Track& track = doc.tracks[t];
      out += track.name;
      for (uint32_t k = 0; k < track.value_count; ++k) {
        out += ' ';
        AppendDouble(out, row[track.first_value + k]);
      }
      out += '\n';
    }
  }
  return out;
}

}  // namespace mocap::formats
