// SPDX-License-Identifier: MIT
// Diagnostics to Python: errors as mocapkit.Error subclasses (mocapkit/_errors.py), warnings
// through the warnings module.
#include <exception>
#include <utility>

#include "bindings.h"

namespace mocap::python {
namespace {

const char* SeverityText(Severity s) {
  switch (s) {
    case Severity::kNote: return "note";
    case Severity::kWarning: return "warning";
    case Severity::kError: return "error";
  }
  return "error";
}

// A diagnostic's fields as keyword arguments of mocapkit.Error / mocapkit.MocapWarning (None
// where the location has no such part).
py::dict LocationFields(const Diagnostic& d) {
  py::dict kw;
  kw["code"] = CodeTag(d.code);
  kw["file"] = d.where.file.empty() ? py::object(py::none()) : py::object(py::str(d.where.file));
  kw["line"] = d.where.line ? py::object(py::int_(d.where.line)) : py::object(py::none());
  kw["column"] = d.where.column ? py::object(py::int_(d.where.column)) : py::object(py::none());
  kw["byte_offset"] = d.where.has_byte_offset ? py::object(py::int_(d.where.byte_offset)) : py::object(py::none());
  kw["json_pointer"] =
      d.where.json_pointer.empty() ? py::object(py::none()) : py::object(py::str(d.where.json_pointer));
  kw["message"] = d.message;
  return kw;
}

py::dict DiagnosticDict(const Diagnostic& d) {
  py::dict out = LocationFields(d);
  out["severity"] = SeverityText(d.severity);
  out["count"] = d.count;
  out["text"] = d.Format();
  return out;
}

const char* ErrorClassName(int exit_code) {
  switch (exit_code) {
    case 1: return "ValidationError";
    case 2: return "UsageError";
    case 4: return "FileError";
    default: return "InputError";
  }
}

}  // namespace

void ThrowDiagnostics(const Diagnostics& diagnostics, int exit_code) {
  CallError e;
  e.exit_code = exit_code;
  e.all = diagnostics;
  for (const Diagnostic& d : diagnostics.items()) {
    if (d.severity == Severity::kError) {
      e.first = d;
      break;
    }
  }
  e.message = e.first ? e.first->Format() : diagnostics.FormatAll();
  throw e;
}

void ThrowMessage(int exit_code, const std::string& message) {
  CallError e;
  e.exit_code = exit_code;
  e.message = message;
  throw e;
}

void EmitWarnings(const Diagnostics& diagnostics) {
  bool any = false;
  for (const Diagnostic& d : diagnostics.items()) any = any || d.severity == Severity::kWarning;
  if (!any) return;
  py::object category = py::module_::import("mocapkit._errors").attr("MocapWarning");
  py::object warn = py::module_::import("warnings").attr("warn");
  for (const Diagnostic& d : diagnostics.items()) {
    if (d.severity != Severity::kWarning) continue;
    py::object warning = category(d.Format(), **LocationFields(d));
    warn(warning, py::arg("stacklevel") = 1);
  }
}

std::string PathText(const py::handle& path) {
  py::object os = py::module_::import("os");
  return py::str(os.attr("fsdecode")(os.attr("fspath")(path)));
}

void BindErrors(py::module_& m) {
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const CallError& e) {
      py::object cls = py::module_::import("mocapkit._errors").attr(ErrorClassName(e.exit_code));
      py::dict kw;
      if (e.first) {
        kw = LocationFields(*e.first);
      } else {
        kw["message"] = e.message;
      }
      py::list all;
      for (const Diagnostic& d : e.all.items()) all.append(DiagnosticDict(d));
      kw["diagnostics"] = all;
      py::object error = cls(e.message, **kw);
      PyErr_SetObject(cls.ptr(), error.ptr());
    }
  });
  m.def("_diagnostic_fields", [] { return py::make_tuple("code", "file", "line", "column", "byte_offset", "json_pointer", "message"); },
        "The location fields every mocapkit.Error and mocapkit.MocapWarning carries.");
}

}  // namespace mocap::python
