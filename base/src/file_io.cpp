// SPDX-License-Identifier: MIT
#include "mocap/base/file_io.h"

#include "mocap/base/atomic_output.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

namespace mocap {

std::optional<std::string> ReadFileBytes(const std::string& path, uint64_t max_bytes, Diagnostics& diagnostics) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    diagnostics.Error(DiagCode::kIo, SourceLocation::File(path), "is a directory, not a file");
    return std::nullopt;
  }
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    diagnostics.Error(DiagCode::kIo, SourceLocation::File(path), std::string("cannot open: ") + std::strerror(errno));
    return std::nullopt;
  }
  std::string bytes;
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec) {
    if (size > max_bytes) {
      std::fclose(f);
      diagnostics.Error(DiagCode::kLimitExceeded, SourceLocation::File(path),
                        "file is " + std::to_string(size) + " bytes, over the limit of " + std::to_string(max_bytes));
      return std::nullopt;
    }
    bytes.reserve(static_cast<size_t>(size));
  }
  char buffer[1 << 16];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, f)) > 0) {
    if (bytes.size() + n > max_bytes) {
      std::fclose(f);
      diagnostics.Error(DiagCode::kLimitExceeded, SourceLocation::File(path), "file exceeds the byte limit of " + std::to_string(max_bytes));
      return std::nullopt;
    }
    bytes.append(buffer, n);
  }
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) {
    diagnostics.Error(DiagCode::kIo, SourceLocation::File(path), "read error");
    return std::nullopt;
  }
  return bytes;
}

bool WriteFileBytes(const std::string& path, std::string_view bytes, Diagnostics& diagnostics) {
  OutputGroup group;
  OutputFile* file = group.transaction().Open(path, diagnostics);
  // Finished at once: a long OBJ sequence must not hold one descriptor per frame.
  return file && file->Write(bytes, diagnostics) && file->Finish(diagnostics) && group.Commit(diagnostics);
}

}  // namespace mocap
