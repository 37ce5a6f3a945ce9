// SPDX-License-Identifier: MIT
// All-or-nothing outputs. Every writer of the suite reaches the disk through an
// OutputTransaction: each output is written to a temporary file in its destination's directory
// (same file system, so the final rename is atomic), flushed and fsync'ed; Commit() renames
// every temporary of the set over its final name, in the order they were started, and fsyncs
// the directories. Before Commit (a failure, a destroyed transaction, SIGINT/SIGTERM with the
// handler installed) the temporaries are removed and existing outputs stay untouched.
//
// Temporaries are named ".<final name>.mocap-tmp.<pid>.<n>" next to the final file. A set of
// two or more files is renamed under a commit journal (".mocap-commit.<pid>.<n>", see
// src/commit_journal.h). After a SIGKILL or a power loss, the next transaction writing into
// that directory cleans up: it completes a set whose renames had started (the journal says
// which) and removes the temporaries of writers that are gone.
//
// Destinations that are not regular files (/dev/null, /dev/full, pipes) are written directly:
// nothing can be renamed over them. An existing output without any write permission bit is
// refused (EACCES), also for root: replacing it by rename would bypass that protection.
//
// Writers join the calling thread's current transaction (OutputGroup); with none current, an
// OutputGroup runs its own, so library callers get per-call atomic outputs too. The CLI makes
// one transaction current for the whole command and commits it only when the command succeeded.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/base/diagnostics.h"

namespace mocap {

// One output of a transaction: an open temporary file (or a device written directly).
// Errors are kIo diagnostics located at the final path with the errno text.
class OutputFile {
 public:
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  ~OutputFile();

  // Appends `bytes` (retrying short writes). False with a diagnostic. A failure of any of these
  // calls makes Commit refuse the whole set.
  bool Write(std::string_view bytes, Diagnostics& diagnostics);
  // Overwrites bytes at `offset` (header patches); the append position is unchanged.
  bool WriteAt(uint64_t offset, std::string_view bytes, Diagnostics& diagnostics);
  // Flushes to the disk (fsync) and closes; Commit does it for files not finished yet.
  bool Finish(Diagnostics& diagnostics);

  const std::string& path() const { return path_; }            // the final name
  const std::string& temp_path() const { return temp_path_; }  // where the bytes go until Commit
  uint64_t bytes_written() const { return bytes_; }

 private:
  friend class OutputTransaction;
  OutputFile() = default;
  // Records the failure (Commit then refuses the whole set) and reports it; false.
  bool Fail(const char* what, int error, Diagnostics& diagnostics);

  std::string path_;       // as the caller gave it (messages)
  std::string target_;     // what Commit renames over: path_, or the file a symlink there points to
  std::string temp_path_;
  int fd_ = -1;
  bool direct_ = false;      // a device or pipe: no temporary, no rename
  bool by_path_ = false;     // written by a library through temp_path (StagePath)
  bool failed_ = false;      // a write, flush or close failed: the set must not be committed
  uint64_t bytes_ = 0;
  uint64_t* budget_used_ = nullptr;  // the transaction's byte count, checked before each write
  uint64_t budget_ = UINT64_MAX;
  std::atomic<char*>* signal_slot_ = nullptr;  // registration of temp_path for the signal handler
};

class OutputTransaction {
 public:
  OutputTransaction() = default;
  ~OutputTransaction();  // aborts when not committed
  OutputTransaction(const OutputTransaction&) = delete;
  OutputTransaction& operator=(const OutputTransaction&) = delete;

  // Starts output `path`: creates and opens its temporary. Null with a diagnostic. The file
  // lives until Commit/Abort; starting the same path twice is an error.
  OutputFile* Open(const std::string& path, Diagnostics& diagnostics);
  // For libraries that write a file by name themselves (Assimp, OpenEXR): the name to give
  // them. The temporary is registered (removed on failure or signal) and fsync'ed by Commit.
  std::optional<std::string> StagePath(const std::string& path, Diagnostics& diagnostics);
  // Renames every temporary over its final name (after finishing the open ones) and fsyncs
  // their directories. On failure the remaining temporaries are removed. The transaction is
  // empty (and reusable) afterwards.
  bool Commit(Diagnostics& diagnostics);
  // Removes `file` (one of this set) and its temporary; the rest of the set is unchanged.
  void Drop(OutputFile* file);
  // Removes every temporary; existing outputs stay as they were. Reusable afterwards.
  void Abort();

  // Refuses (kLimitExceeded) any write that would take the bytes of the set over `max_bytes`.
  void set_max_bytes(uint64_t max_bytes) { max_bytes_ = max_bytes; }
  uint64_t max_bytes() const { return max_bytes_; }
  bool empty() const { return files_.empty(); }

  // The calling thread's current transaction, or null.
  static OutputTransaction* Current();

 private:
  friend class CurrentOutputScope;
  // A member for `path`: resolved, checked, its temporary registered (and created when `open`).
  std::unique_ptr<OutputFile> Start(const std::string& path, bool open, Diagnostics& diagnostics);
  bool FinishAll(Diagnostics& diagnostics);

  std::vector<std::unique_ptr<OutputFile>> files_;
  uint64_t max_bytes_ = UINT64_MAX;
  uint64_t bytes_used_ = 0;
};

// Makes `transaction` the calling thread's current one for this scope's lifetime.
class CurrentOutputScope {
 public:
  explicit CurrentOutputScope(OutputTransaction& transaction);
  ~CurrentOutputScope();
  CurrentOutputScope(const CurrentOutputScope&) = delete;
  CurrentOutputScope& operator=(const CurrentOutputScope&) = delete;

 private:
  OutputTransaction* previous_;
};

// What a writer uses: the current transaction, or one of its own when there is none. Commit()
// commits an own transaction and is a no-op on a joined one (its owner commits); destroying the
// group uncommitted aborts an own transaction. `make_current`: an own transaction is current
// while the group lives, so that nested writes (WriteFileBytes) join it; a group that outlives
// the function creating it (a streaming writer) passes false.
class OutputGroup {
 public:
  explicit OutputGroup(bool make_current = true);
  OutputGroup(const OutputGroup&) = delete;
  OutputGroup& operator=(const OutputGroup&) = delete;
  ~OutputGroup();

  OutputTransaction& transaction() { return *transaction_; }
  bool Commit(Diagnostics& diagnostics);

 private:
  std::unique_ptr<OutputTransaction> own_;
  std::optional<CurrentOutputScope> scope_;
  OutputTransaction* transaction_;
};

// Installs SIGINT and SIGTERM handlers that unlink every registered temporary (async-signal-
// safe: unlink of paths formatted beforehand) and exit with status 128 + signal. A signal that
// arrives while Commit renames a set takes effect once the whole set is in place.
void InstallOutputSignalHandlers();

// Bytes available to an unprivileged user on the file system that holds `path`'s directory
// (statvfs f_bavail x f_frsize); nullopt when it cannot be asked.
std::optional<uint64_t> FreeBytesFor(const std::string& path);

}  // namespace mocap
