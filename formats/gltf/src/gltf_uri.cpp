// SPDX-License-Identifier: MIT
// The one filesystem entry point of the glTF reader: URI policy and beneath-root file reads.
#include <fcntl.h>
#include <linux/openat2.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <array>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "gltf_internal.h"

namespace mocap::formats::gltf_internal {
namespace {

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool IsWindowsDeviceName(std::string_view component) {
  std::string stem(component.substr(0, component.find('.')));
  for (char& c : stem) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  static constexpr std::array<const char*, 4> kFixed = {"CON", "PRN", "AUX", "NUL"};
  for (const char* name : kFixed) {
    if (stem == name) return true;
  }
  return stem.size() == 4 && (stem.rfind("COM", 0) == 0 || stem.rfind("LPT", 0) == 0) && stem[3] >= '0' &&
         stem[3] <= '9';
}

}  // namespace

std::optional<std::string> PercentDecode(std::string_view uri, bool plus_is_space) {
  std::string out;
  out.reserve(uri.size());
  for (size_t i = 0; i < uri.size(); ++i) {
    const char c = uri[i];
    if (c == '%') {
      if (i + 2 >= uri.size()) return std::nullopt;
      const int hi = HexValue(uri[i + 1]);
      const int lo = HexValue(uri[i + 2]);
      if (hi < 0 || lo < 0) return std::nullopt;
      out.push_back(static_cast<char>(hi * 16 + lo));
      i += 2;
    } else if (c == '+' && plus_is_space) {
      out.push_back(' ');
    } else {
      out.push_back(c);
    }
  }
  return out;
}

std::string RelativePathProblem(std::string_view path) {
  if (path.empty()) return "empty path";
  if (path.find('\0') != std::string_view::npos) return "NUL byte in path";
  if (path.find('\\') != std::string_view::npos) return "backslash in path (Windows or UNC path)";
  if (path.find(':') != std::string_view::npos) return "':' in path (scheme, drive letter or stream)";
  if (path.front() == '/') return "absolute path";
  if (path.front() == '~') return "home-directory path";
  if (path.find('$') != std::string_view::npos || path.find('`') != std::string_view::npos) {
    return "shell expansion characters in path";
  }
  size_t begin = 0;
  while (begin <= path.size()) {
    size_t end = path.find('/', begin);
    if (end == std::string_view::npos) end = path.size();
    const std::string_view component = path.substr(begin, end - begin);
    if (component.empty()) return "empty path component";
    if (component == "..") return "'..' component escapes the asset folder";
    if (IsWindowsDeviceName(component)) return "device name '" + std::string(component) + "'";
    for (unsigned char c : component) {
      if (c < 0x20) return "control character in path";
    }
    begin = end + 1;
  }
  return {};
}

std::string UriProblem(std::string_view uri) {
  if (uri.rfind("data:", 0) == 0) return {};
  if (uri.find("://") != std::string_view::npos) return "URI scheme other than data: is not allowed";
  for (bool plus : {false, true}) {
    const auto decoded = PercentDecode(uri, plus);
    if (!decoded) return "malformed percent escape";
    std::string problem = RelativePathProblem(*decoded);
    if (!problem.empty()) return problem;
  }
  return {};
}

bool ReadFileBeneath(const std::string& root, const std::string& relative, uint64_t max_bytes,
                     std::vector<unsigned char>& out, std::string& error) {
  if (const std::string problem = RelativePathProblem(relative); !problem.empty()) {
    error = problem;
    return false;
  }
  const int dir = ::open(root.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir < 0) {
    error = std::string("cannot open asset folder: ") + std::strerror(errno);
    return false;
  }
  open_how how{};
  how.flags = O_RDONLY | O_CLOEXEC;
  how.resolve = RESOLVE_BENEATH | RESOLVE_NO_SYMLINKS | RESOLVE_NO_MAGICLINKS;
  int fd = static_cast<int>(::syscall(SYS_openat2, dir, relative.c_str(), &how, sizeof how));
  if (fd < 0 && errno == ENOSYS) {
    // Kernels before 5.6: refuse symlinks on every component, then check the real path.
    std::error_code ec;
    std::filesystem::path p = std::filesystem::path(root);
    for (const auto& part : std::filesystem::path(relative)) {
      p /= part;
      if (std::filesystem::is_symlink(p, ec)) {
        ::close(dir);
        error = "symbolic link in path";
        return false;
      }
    }
    fd = ::openat(dir, relative.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  }
  const int open_errno = errno;
  ::close(dir);
  if (fd < 0) {
    error = std::string("cannot open: ") + std::strerror(open_errno);
    return false;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    error = "not a regular file";
    return false;
  }
  if (static_cast<uint64_t>(st.st_size) > max_bytes) {
    ::close(fd);
    error = "file larger than the configured limit";
    return false;
  }
  out.resize(static_cast<size_t>(st.st_size));
  size_t done = 0;
  while (done < out.size()) {
    const ssize_t n = ::read(fd, out.data() + done, out.size() - done);
    if (n <= 0) {
      if (n < 0 && errno == EINTR) continue;
      ::close(fd);
      error = "read error";
      return false;
    }
    done += static_cast<size_t>(n);
  }
  ::close(fd);
  return true;
}

}  // namespace mocap::formats::gltf_internal
