// SPDX-License-Identifier: MIT
#include "commit_journal.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <set>
#include <string_view>

namespace mocap::detail {
namespace {

constexpr std::string_view kJournalPrefix = ".mocap-commit.";
constexpr std::string_view kTempMarker = ".mocap-tmp.";
// NUL-separated fields (no file name holds a NUL): header, temp, target, ..., end marker.
constexpr std::string_view kHeader = "mocap-commit-1";
constexpr std::string_view kEnd = "end";

std::atomic<uint64_t> g_journal_counter{0};
std::mutex g_recovered_mutex;
std::set<std::string> g_recovered;  // directories already recovered by this process

bool WriteAll(int fd, const std::string& bytes) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<size_t>(n);
  }
  return true;
}

void SyncDirectory(const std::string& directory) {
  const int fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  (void)::fsync(fd);
  ::close(fd);
}

// The pid in "<prefix><pid>.<n>" or "...<marker><pid>.<n>"; 0 when the name has none.
pid_t PidAfter(std::string_view name, size_t at) {
  const size_t dot = name.find('.', at);
  if (dot == std::string_view::npos || dot == at) return 0;
  pid_t pid = 0;
  for (size_t i = at; i < dot; ++i) {
    if (name[i] < '0' || name[i] > '9') return 0;
    pid = pid * 10 + (name[i] - '0');
    if (pid > 1 << 30) return 0;
  }
  return pid;
}

// True when `pid` may still run (kill(pid, 0) finds it, or it is not ours to ask about).
bool Alive(pid_t pid) { return pid == ::getpid() || ::kill(pid, 0) == 0 || errno == EPERM; }

std::vector<std::string> SplitFields(const std::string& bytes) {
  std::vector<std::string> fields;
  size_t start = 0;
  for (size_t i = 0; i < bytes.size(); ++i) {
    if (bytes[i] != '\0') continue;
    fields.emplace_back(bytes, start, i - start);
    start = i + 1;
  }
  return fields;
}

std::optional<std::string> ReadSmallFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  std::string bytes;
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    bytes.append(buffer, static_cast<size_t>(n));
    if (bytes.size() > (64u << 20)) break;
  }
  ::close(fd);
  return bytes;
}

// Finishes (complete journal) or rolls back (torn journal) one journal of a dead process.
void Recover(const std::string& journal, Diagnostics& d) {
  const std::optional<std::string> bytes = ReadSmallFile(journal);
  if (!bytes) return;
  const std::vector<std::string> fields = SplitFields(*bytes);
  const bool complete = fields.size() >= 3 && fields.front() == kHeader && fields.back() == kEnd && fields.size() % 2 == 0;
  size_t moved = 0, removed = 0;
  std::set<std::string> directories;
  for (size_t i = 1; i + 1 < fields.size(); i += 2) {
    const std::string& temp = fields[i];
    // Only our own temporaries are touched, whatever a damaged journal says.
    if (temp.find(kTempMarker) == std::string::npos) continue;
    struct stat st {};
    if (::lstat(temp.c_str(), &st) != 0) continue;  // already renamed before the process died
    if (!complete) {
      removed += ::unlink(temp.c_str()) == 0 ? 1 : 0;
    } else if (::rename(temp.c_str(), fields[i + 1].c_str()) == 0) {
      ++moved;
      directories.insert(std::filesystem::path(fields[i + 1]).parent_path().string());
    }
  }
  for (const std::string& dir : directories) SyncDirectory(dir);
  ::unlink(journal.c_str());
  if (moved > 0 || removed > 0) {
    d.Note(DiagCode::kIo, SourceLocation::File(journal),
           complete ? "completed a set of outputs whose writer was killed while moving it into place (" + std::to_string(moved) + " files)"
                    : "removed " + std::to_string(removed) + " temporaries of a writer killed before it moved any into place");
  }
}

}  // namespace

std::optional<std::string> WriteCommitJournal(const std::string& directory, const std::vector<RenamePair>& pairs,
                                              Diagnostics& d) {
  std::string bytes(kHeader);
  bytes += '\0';
  for (const RenamePair& pair : pairs) {
    bytes += pair.temp;
    bytes += '\0';
    bytes += pair.target;
    bytes += '\0';
  }
  bytes += kEnd;
  bytes += '\0';
  const std::string path = (std::filesystem::path(directory) / (std::string(kJournalPrefix) + std::to_string(::getpid()) + "." +
                                                                std::to_string(++g_journal_counter)))
                               .string();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  const bool ok = fd >= 0 && WriteAll(fd, bytes) && ::fsync(fd) == 0;
  const int error = errno;
  if (fd >= 0) ::close(fd);
  if (!ok) {
    ::unlink(path.c_str());
    d.Error(DiagCode::kIo, SourceLocation::File(path), std::string("cannot write the commit journal: ") + std::strerror(error));
    return std::nullopt;
  }
  SyncDirectory(directory);
  return path;
}

void RecoverInterruptedCommits(const std::string& directory, Diagnostics& d) {
  std::error_code ec;
  const std::string key = std::filesystem::weakly_canonical(directory, ec).string();
  {
    std::lock_guard<std::mutex> lock(g_recovered_mutex);
    if (!g_recovered.insert(ec ? directory : key).second) return;
  }
  DIR* dir = ::opendir(directory.c_str());
  if (!dir) return;
  std::vector<std::string> journals, temporaries;
  while (const dirent* entry = ::readdir(dir)) {
    const std::string_view name(entry->d_name);
    if (name.substr(0, kJournalPrefix.size()) == kJournalPrefix) {
      const pid_t pid = PidAfter(name, kJournalPrefix.size());
      if (pid > 0 && !Alive(pid)) journals.emplace_back(name);
    } else if (const size_t at = name.rfind(kTempMarker); name.size() > 1 && name[0] == '.' && at != std::string_view::npos) {
      const pid_t pid = PidAfter(name, at + kTempMarker.size());
      if (pid > 0 && !Alive(pid)) temporaries.emplace_back(name);
    }
  }
  ::closedir(dir);
  const std::filesystem::path base(directory);
  for (const std::string& journal : journals) Recover((base / journal).string(), d);
  // Temporaries of dead processes that no journal moved: the unfinished outputs of a killed writer.
  size_t removed = 0;
  for (const std::string& temp : temporaries) removed += ::unlink((base / temp).c_str()) == 0 ? 1 : 0;
  if (removed > 0) {
    d.Note(DiagCode::kIo, SourceLocation::File(directory),
           "removed " + std::to_string(removed) + " temporaries left by a killed writer");
  }
}

int CommitCrashAfter() {
  const char* text = std::getenv("MOCAP_TEST_COMMIT_CRASH");
  return text ? std::atoi(text) : 0;
}

}  // namespace mocap::detail
