// SPDX-License-Identifier: MIT
#include "mocap/base/atomic_output.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <set>

#include "commit_journal.h"
#include "mocap/base/atomic_output_testing.h"

namespace mocap {
namespace {

// ---- Registry of temporaries for the signal handler ----------------------------------------
// Fixed blocks of slots that are never freed, so the handler can walk them at any time. A slot
// holds a heap copy of a temporary's path; whoever exchanges it to null owns it (the handler
// unlinks it, the writer frees it), so the two never use the same string at once.
struct SlotBlock {
  static constexpr size_t kSlots = 256;
  std::atomic<char*> slots[kSlots] = {};
  std::atomic<SlotBlock*> next{nullptr};
};
SlotBlock g_first_block;
std::mutex g_register_mutex;  // serializes registrations (the handler takes no lock)

std::atomic<char*>* RegisterTemporary(const std::string& path) {
  char* copy = new char[path.size() + 1];
  std::memcpy(copy, path.c_str(), path.size() + 1);
  std::lock_guard<std::mutex> lock(g_register_mutex);
  for (SlotBlock* block = &g_first_block;; block = block->next.load()) {
    for (std::atomic<char*>& slot : block->slots) {
      char* expected = nullptr;
      if (slot.compare_exchange_strong(expected, copy)) return &slot;
    }
    if (!block->next.load()) block->next.store(new SlotBlock);
  }
}

void UnregisterTemporary(std::atomic<char*>*& slot) {
  if (!slot) return;
  delete[] slot->exchange(nullptr);
  slot = nullptr;
}

// While a transaction renames its files, a signal waits for the set to be complete (the
// handler records it and Commit acts on it), so that SIGINT/SIGTERM never leave half a set.
std::atomic<bool> g_committing{false};
std::atomic<int> g_deferred_signal{0};

extern "C" void RemoveTemporariesAndExit(int signal_number) {
  if (g_committing.load()) {
    g_deferred_signal.store(signal_number);
    return;
  }
  for (SlotBlock* block = &g_first_block; block; block = block->next.load()) {
    for (std::atomic<char*>& slot : block->slots) {
      if (char* path = slot.exchange(nullptr)) ::unlink(path);
    }
  }
  ::_exit(128 + signal_number);
}

// ---- Fault injection (atomic_output_testing.h) ----------------------------------------------
std::atomic<uint64_t> g_write_calls{0};
std::atomic<uint64_t> g_fault_at{0};
std::atomic<testing::WriteFault> g_fault{testing::WriteFault::kNone};
std::atomic<bool> g_fail_next{false};
std::once_flag g_fault_from_environment;

void ReadFaultFromEnvironment() {
  const char* text = std::getenv("MOCAP_TEST_WRITE_FAULT");
  if (!text) return;
  char* end = nullptr;
  const unsigned long long n = std::strtoull(text, &end, 10);
  if (end == text || *end != ':' || n == 0) return;
  const std::string kind(end + 1);
  testing::WriteFault fault = testing::WriteFault::kNone;
  if (kind == "short") fault = testing::WriteFault::kShort;
  if (kind == "short-resume") fault = testing::WriteFault::kShortResume;
  if (kind == "enospc") fault = testing::WriteFault::kEnospc;
  if (kind == "eio") fault = testing::WriteFault::kEio;
  // Set here, not through SetWriteFault, which would wait on the once_flag being run.
  g_fault_at = n;
  g_fault = fault;
}

// write(2) or pwrite(2) (offset >= 0) with the armed fault applied.
ssize_t WriteSome(int fd, const char* data, size_t size, off_t offset) {
  std::call_once(g_fault_from_environment, ReadFaultFromEnvironment);
  const uint64_t call = ++g_write_calls;
  if (g_fail_next.exchange(false)) {
    errno = ENOSPC;
    return -1;
  }
  const testing::WriteFault fault = call == g_fault_at.load() ? g_fault.load() : testing::WriteFault::kNone;
  if (fault == testing::WriteFault::kEnospc || fault == testing::WriteFault::kEio) {
    errno = fault == testing::WriteFault::kEnospc ? ENOSPC : EIO;
    return -1;
  }
  if ((fault == testing::WriteFault::kShort || fault == testing::WriteFault::kShortResume) && size > 1) {
    size /= 2;
    if (fault == testing::WriteFault::kShort) g_fail_next = true;
  }
  return offset < 0 ? ::write(fd, data, size) : ::pwrite(fd, data, size, offset);
}

// Writes all of `bytes` at `offset` (< 0: at the file position); 0 or the errno.
int WriteFully(int fd, std::string_view bytes, off_t offset) {
  const char* p = bytes.data();
  size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = WriteSome(fd, p, left, offset);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (n == 0) return EIO;  // write(2) storing nothing without an error: give up, not spin
    p += n;
    left -= static_cast<size_t>(n);
    if (offset >= 0) offset += n;
  }
  return 0;
}

// fsync that accepts what devices and pipes answer (they have nothing to flush).
int SyncFd(int fd) {
  if (::fsync(fd) == 0 || errno == EINVAL || errno == EROFS || errno == ENOTSUP) return 0;
  return errno;
}

thread_local OutputTransaction* g_current = nullptr;
std::atomic<uint64_t> g_temp_counter{0};

std::string ParentDirectory(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

// ".<name>.mocap-tmp.<pid>.<n>" beside `path` (the name shortened to stay under NAME_MAX).
std::string TemporaryName(const std::string& path) {
  const std::filesystem::path p(path);
  std::string name = p.filename().string().substr(0, 200);
  const std::string temp = "." + name + ".mocap-tmp." + std::to_string(::getpid()) + "." + std::to_string(++g_temp_counter);
  return (p.parent_path() / temp).string();
}

std::string ErrnoText(int error) { return std::strerror(error); }

}  // namespace

namespace testing {
void SetWriteFault(uint64_t n, WriteFault fault) {
  std::call_once(g_fault_from_environment, [] {});  // a test's own setting wins over the environment
  g_write_calls = 0;
  g_fail_next = false;
  g_fault_at = n;
  g_fault = fault;
}
uint64_t WriteCallCount() { return g_write_calls.load(); }
}  // namespace testing

// ---- OutputFile ------------------------------------------------------------------------------
OutputFile::~OutputFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!direct_ && !temp_path_.empty() && signal_slot_) ::unlink(temp_path_.c_str());
  UnregisterTemporary(signal_slot_);
}

bool OutputFile::Fail(const char* what, int error, Diagnostics& d) {
  failed_ = true;
  d.Error(DiagCode::kIo, SourceLocation::File(path_), std::string(what) + ": " + ErrnoText(error));
  return false;
}

bool OutputFile::Write(std::string_view bytes, Diagnostics& d) {
  if (fd_ < 0) return Fail("cannot write", EBADF, d);
  if (bytes.size() > budget_ - *budget_used_) {
    failed_ = true;
    d.Error(DiagCode::kLimitExceeded, SourceLocation::File(path_),
            "output would exceed the output budget of " + std::to_string(budget_) + " bytes (--max-output-bytes)");
    return false;
  }
  if (const int error = WriteFully(fd_, bytes, -1); error != 0) return Fail("cannot write", error, d);
  bytes_ += bytes.size();
  *budget_used_ += bytes.size();
  return true;
}

bool OutputFile::WriteAt(uint64_t offset, std::string_view bytes, Diagnostics& d) {
  if (fd_ < 0) return Fail("cannot write", EBADF, d);
  if (offset + bytes.size() > bytes_) return Fail("cannot patch beyond the bytes written", EINVAL, d);
  if (const int error = WriteFully(fd_, bytes, static_cast<off_t>(offset)); error != 0) return Fail("cannot write", error, d);
  return true;
}

bool OutputFile::Finish(Diagnostics& d) {
  if (fd_ < 0) return true;
  const int sync_error = SyncFd(fd_);
  const int close_error = ::close(fd_) == 0 ? 0 : errno;
  fd_ = -1;
  if (sync_error != 0) return Fail("cannot flush to disk (fsync)", sync_error, d);
  if (close_error != 0) return Fail("cannot close", close_error, d);
  return true;
}

// ---- OutputTransaction -------------------------------------------------------------------------
OutputTransaction::~OutputTransaction() { Abort(); }

OutputTransaction* OutputTransaction::Current() { return g_current; }

std::unique_ptr<OutputFile> OutputTransaction::Start(const std::string& path, bool open, Diagnostics& d) {
  std::unique_ptr<OutputFile> file(new OutputFile);
  file->path_ = path;
  file->target_ = path;
  file->budget_used_ = &bytes_used_;
  file->budget_ = max_bytes_;
  for (const auto& other : files_) {
    if (other->path_ == path) {
      d.Error(DiagCode::kIo, SourceLocation::File(path), "written twice by one command");
      return nullptr;
    }
  }
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0 && S_ISLNK(st.st_mode)) {
    // Replace the file the link points to, not the link.
    if (char* resolved = ::realpath(path.c_str(), nullptr)) {
      file->target_ = resolved;
      std::free(resolved);
    }
  }
  const bool exists = ::stat(file->target_.c_str(), &st) == 0;
  if (exists && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode)) {
    file->direct_ = true;  // a device or pipe: written in place
    file->temp_path_ = path;
    if (open && (file->fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC)) < 0) {
      file->Fail("cannot open", errno, d);
      return nullptr;
    }
    return file;
  }
  if (exists && (S_ISDIR(st.st_mode) || (st.st_mode & 0222) == 0 || ::access(file->target_.c_str(), W_OK) != 0)) {
    file->Fail(S_ISDIR(st.st_mode) ? "is a directory" : "cannot replace a read-only file", S_ISDIR(st.st_mode) ? EISDIR : EACCES, d);
    return nullptr;
  }
  // A set another process was killed in the middle of moving into place is completed first.
  detail::RecoverInterruptedCommits(ParentDirectory(file->target_), d);
  file->temp_path_ = TemporaryName(file->target_);
  // Registered before it exists, so that no moment has a temporary the handler does not know.
  file->signal_slot_ = RegisterTemporary(file->temp_path_);
  const int fd = ::open(file->temp_path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) {
    const int error = errno;
    UnregisterTemporary(file->signal_slot_);
    d.Error(DiagCode::kIo, SourceLocation::File(path),
            "cannot create a temporary file in " + ParentDirectory(file->target_) + ": " + ErrnoText(error));
    return nullptr;
  }
  if (exists) (void)::fchmod(fd, st.st_mode & 07777);  // the new version keeps the old one's permissions
  if (open) {
    file->fd_ = fd;
  } else {
    ::close(fd);
  }
  return file;
}

OutputFile* OutputTransaction::Open(const std::string& path, Diagnostics& d) {
  std::unique_ptr<OutputFile> file = Start(path, true, d);
  if (!file) return nullptr;
  files_.push_back(std::move(file));
  return files_.back().get();
}

std::optional<std::string> OutputTransaction::StagePath(const std::string& path, Diagnostics& d) {
  std::unique_ptr<OutputFile> file = Start(path, false, d);
  if (!file) return std::nullopt;
  file->by_path_ = true;
  files_.push_back(std::move(file));
  return files_.back()->temp_path_;
}

// Finishes the open files and flushes those a library wrote by name, counting their bytes.
bool OutputTransaction::FinishAll(Diagnostics& d) {
  for (const auto& file : files_) {
    if (file->failed_) {
      d.Error(DiagCode::kIo, SourceLocation::File(file->path_), "not written: an earlier write to it failed");
      return false;
    }
    if (!file->by_path_) {
      if (!file->Finish(d)) return false;
      continue;
    }
    if (file->direct_) continue;
    const int fd = ::open(file->temp_path_.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return file->Fail("cannot reopen the written temporary", errno, d);
    struct stat st {};
    const int error = ::fstat(fd, &st) == 0 ? SyncFd(fd) : errno;
    ::close(fd);
    if (error != 0) return file->Fail("cannot flush to disk (fsync)", error, d);
    bytes_used_ += static_cast<uint64_t>(st.st_size);
    if (bytes_used_ > max_bytes_) {
      d.Error(DiagCode::kLimitExceeded, SourceLocation::File(file->path_),
              "output exceeds the output budget of " + std::to_string(max_bytes_) + " bytes (--max-output-bytes)");
      return false;
    }
  }
  return true;
}

bool OutputTransaction::Commit(Diagnostics& d) {
  if (!FinishAll(d)) {
    Abort();
    return false;
  }
  std::set<std::string> directories;
  bool ok = true;
  // Two or more renames are journaled (commit_journal.h), so that a kill between them is
  // completed by the next writer into that directory instead of leaving half a set.
  std::vector<detail::RenamePair> pairs;
  for (const auto& file : files_) {
    if (file->direct_) continue;
    std::error_code ec;
    pairs.push_back({std::filesystem::absolute(file->temp_path_, ec).string(), std::filesystem::absolute(file->target_, ec).string()});
  }
  std::optional<std::string> journal;
  if (pairs.size() >= 2) {
    journal = detail::WriteCommitJournal(ParentDirectory(pairs.front().target), pairs, d);
    if (!journal) {
      Abort();
      return false;
    }
  }
  const int crash_after = journal ? detail::CommitCrashAfter() : 0;
  int renamed = 0;
  g_committing = true;
  for (const auto& file : files_) {
    if (file->direct_) continue;
    if (::rename(file->temp_path_.c_str(), file->target_.c_str()) != 0) {
      // Outputs renamed before stay; the rest are removed with their temporaries below.
      ok = file->Fail("cannot move the finished temporary into place", errno, d);
      break;
    }
    UnregisterTemporary(file->signal_slot_);
    directories.insert(ParentDirectory(file->target_));
    if (++renamed == crash_after) ::_exit(137);
  }
  g_committing = false;
  if (const int signal_number = g_deferred_signal.exchange(0)) {
    Abort();
    RemoveTemporariesAndExit(signal_number);
  }
  for (const std::string& dir : directories) {
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    const int error = fd < 0 ? errno : SyncFd(fd);
    if (fd >= 0) ::close(fd);
    if (error != 0) {
      d.Error(DiagCode::kIo, SourceLocation::File(dir), "cannot flush the directory to disk (fsync): " + ErrnoText(error));
      ok = false;
    }
  }
  if (journal) {
    ::unlink(journal->c_str());
    if (const int fd = ::open(ParentDirectory(pairs.front().target).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); fd >= 0) {
      (void)SyncFd(fd);
      ::close(fd);
    }
  }
  Abort();
  return ok;
}

void OutputTransaction::Drop(OutputFile* file) {
  std::erase_if(files_, [file](const std::unique_ptr<OutputFile>& f) { return f.get() == file; });
}

void OutputTransaction::Abort() {
  files_.clear();  // each file closes and unlinks its temporary
  bytes_used_ = 0;
}

CurrentOutputScope::CurrentOutputScope(OutputTransaction& transaction) : previous_(g_current) { g_current = &transaction; }
CurrentOutputScope::~CurrentOutputScope() { g_current = previous_; }

OutputGroup::OutputGroup(bool make_current) : transaction_(OutputTransaction::Current()) {
  if (transaction_) return;
  own_ = std::make_unique<OutputTransaction>();
  transaction_ = own_.get();
  if (make_current) scope_.emplace(*own_);
}

OutputGroup::~OutputGroup() {
  scope_.reset();
  if (own_) own_->Abort();
}

bool OutputGroup::Commit(Diagnostics& d) { return own_ ? own_->Commit(d) : true; }

void InstallOutputSignalHandlers() {
  struct sigaction action {};
  action.sa_handler = RemoveTemporariesAndExit;
  sigemptyset(&action.sa_mask);
  sigaddset(&action.sa_mask, SIGINT);
  sigaddset(&action.sa_mask, SIGTERM);
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);
}

std::optional<uint64_t> FreeBytesFor(const std::string& path) {
  struct statvfs fs {};
  if (::statvfs(ParentDirectory(path).c_str(), &fs) != 0) return std::nullopt;
  return static_cast<uint64_t>(fs.f_bavail) * static_cast<uint64_t>(fs.f_frsize);
}

}  // namespace mocap
