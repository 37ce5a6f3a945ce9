// SPDX-License-Identifier: MIT
#include "mocap/base/diagnostics.h"

#include <cstdio>

namespace mocap {

std::string CodeTag(DiagCode code) {
  const unsigned n = static_cast<unsigned>(code);
  const char* prefix = "GEN";
  unsigned base = 0;
  if (n >= 1000) prefix = "BODY", base = 1000;
  else if (n >= 900) prefix = "MH", base = 900;
  else if (n >= 800) prefix = "RTG", base = 800;
  else if (n >= 700) prefix = "SKIN", base = 700;
  else if (n >= 600) prefix = "CACHE", base = 600;
  else if (n >= 500) prefix = "ASSIMP", base = 500;
  else if (n >= 400) prefix = "GLTF", base = 400;
  else if (n >= 300) prefix = "AMC", base = 300;
  else if (n >= 200) prefix = "ASF", base = 200;
  else if (n >= 100) prefix = "BVH", base = 100;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%s%03u", prefix, n - base);
  return buf;
}

std::string JsonPointerAppend(std::string_view pointer, std::string_view token) {
  std::string out(pointer);
  out.reserve(out.size() + token.size() + 1);
  out += '/';
  for (char c : token) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

std::string Diagnostic::Format() const {
  std::string out = where.file.empty() ? std::string("<input>") : where.file;
  if (where.line > 0) {
    out += ':';
    out += std::to_string(where.line);
    if (where.column > 0) {
      out += ':';
      out += std::to_string(where.column);
    }
  } else if (where.has_byte_offset) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "+0x%llx", static_cast<unsigned long long>(where.byte_offset));
    out += buf;
  }
  out += ": ";
  out += severity == Severity::kError ? "error" : severity == Severity::kWarning ? "warning" : "note";
  out += '[';
  out += CodeTag(code);
  out += "]: ";
  if (!where.json_pointer.empty()) {
    out += where.json_pointer;
    out += ": ";
  }
  out += message;
  if (count > 1) {
    out += " (x";
    out += std::to_string(count);
    out += ')';
  }
  return out;
}

void Diagnostics::Report(Diagnostic d) {
  if (d.severity == Severity::kError) ++error_count_;
  if (d.severity == Severity::kWarning) ++warning_count_;
  if (d.severity != Severity::kError) {
    for (Diagnostic& old : items_) {
      if (old.severity == d.severity && old.code == d.code && old.message == d.message) {
        ++old.count;
        return;
      }
    }
  }
  if (items_.size() < max_items_) items_.push_back(std::move(d));
}

void Diagnostics::Error(DiagCode code, SourceLocation where, std::string message) {
  Report({Severity::kError, code, std::move(where), std::move(message)});
}
void Diagnostics::Warning(DiagCode code, SourceLocation where, std::string message) {
  Report({Severity::kWarning, code, std::move(where), std::move(message)});
}
void Diagnostics::Note(DiagCode code, SourceLocation where, std::string message) {
  Report({Severity::kNote, code, std::move(where), std::move(message)});
}

void Diagnostics::Append(const Diagnostics& other) {
  for (const Diagnostic& d : other.items_) {
    for (uint32_t i = 0; i < d.count; ++i) {
      Diagnostic copy = d;
      copy.count = 1;
      Report(std::move(copy));
    }
  }
  // Errors dropped by other's cap still count.
  uint32_t stored_errors = 0;
  for (const Diagnostic& d : other.items_) stored_errors += d.severity == Severity::kError ? 1 : 0;
  error_count_ += other.error_count_ - stored_errors;
}

void Diagnostics::PromoteWarnings() {
  for (Diagnostic& d : items_) {
    if (d.severity == Severity::kWarning) {
      d.severity = Severity::kError;
      error_count_ += d.count;
    }
  }
  warning_count_ = 0;
}

void Diagnostics::PromoteWarningsIfLossy() {
  for (const Diagnostic& d : items_) {
    // An assumed unit is refused like a loss: the output's size may be wrong.
    if ((d.code == DiagCode::kLossy || d.code == DiagCode::kUnits) && d.severity == Severity::kWarning) {
      PromoteWarnings();
      return;
    }
  }
}

std::string Diagnostics::FormatAll() const {
  std::string out;
  for (const Diagnostic& d : items_) out += d.Format() + "\n";
  return out;
}

}  // namespace mocap
