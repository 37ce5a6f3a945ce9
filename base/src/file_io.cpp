// SPDX-License-Identifier: MIT
#include "mocap/base/file_io.h"

#include "mocap/base/atomic_output.h"
#include "mocap/base/cores.h"
#include "mocap/base/huge_pages.h"

#include <algorithm>
#include <cerrno>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <new>
#include <thread>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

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

namespace {

// `size` + 1 bytes of anonymous memory, in huge pages where the kernel gives them, not yet backed
// (the reader backs each part as it reads it: ReadWhole); throws std::bad_alloc as `new` does.
FileBuffer AllocateFileBuffer(size_t size) {
  const size_t length = size + 1;
  // From a 2 MiB boundary, so that the buffer's huge pages are its own 2 MiB parts (TextTrail
  // gives back whole ones): mapped 2 MiB longer and the ends cut off.
  constexpr size_t kHugePage = kHugePageBytes;
  static const size_t page = static_cast<size_t>(::sysconf(_SC_PAGESIZE));
  const size_t mapped = (length + page - 1) / page * page;
  const size_t reach = mapped >= kHugePage ? mapped + kHugePage : mapped;
  char* const start = static_cast<char*>(::mmap(nullptr, reach, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0));
  if (start == MAP_FAILED) throw std::bad_alloc();
  char* p = start;
  if (reach > mapped) {
    p = reinterpret_cast<char*>((reinterpret_cast<uintptr_t>(start) + kHugePage - 1) & ~uintptr_t{kHugePage - 1});
    if (p > start) ::munmap(start, static_cast<size_t>(p - start));
    if (start + reach > p + mapped) ::munmap(p + mapped, static_cast<size_t>(start + reach - (p + mapped)));
  }
  AdviseHugePages(p, length);
  FileBuffer out;
  out.bytes = std::unique_ptr<char, FileBuffer::Unmap>(static_cast<char*>(p), FileBuffer::Unmap{length});
  return out;
}

}  // namespace

void FileBuffer::Unmap::operator()(char* p) const { ::munmap(p, length); }

struct FileBuffer::Source {
  int fd = -1;
  struct stat read_as {};  // when it was read: a later read of a part must find it unchanged
  std::mutex mutex;
  // [begin, end) ranges not in memory: given back (whole pages), or not yet read (a lazy buffer).
  std::vector<std::pair<size_t, size_t>> released;
  // Ranges being read in by a Restore, outside the lock: not in memory yet either.
  std::vector<std::pair<size_t, size_t>> reading;
  std::condition_variable read;  // a Restore's reads are done
  // A read failed or found the file changed: every later Restore and CopyOut fails too, so that
  // no reader goes on with bytes of two versions of the file.
  bool failed = false;
};

void FileBuffer::SourceDeleter::operator()(Source* source) const {
  ::close(source->fd);
  delete source;
}

namespace {

// Reads [offset, offset + length) of `fd` into `out`; false on a read error or an early end.
bool ReadAt(int fd, char* out, size_t length, size_t offset) {
  while (length > 0) {
    const ssize_t n = ::pread(fd, out, length, static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    out += n;
    length -= static_cast<size_t>(n);
    offset += static_cast<size_t>(n);
  }
  return true;
}

// ReadAt in pieces of kScannedPieceBytes, each scanned for a NUL byte just after it is read,
// while it is in the core's cache: `first_nul` becomes the file offset of the first one, and
// is left alone when there is none.
constexpr size_t kScannedPieceBytes = size_t{256} << 10;
bool ReadAtScanning(int fd, char* out, size_t length, size_t offset, size_t& first_nul) {
  bool found = false;
  for (size_t done = 0; done < length;) {
    const size_t n = std::min(kScannedPieceBytes, length - done);
    if (!ReadAt(fd, out + done, n, offset + done)) return false;
    if (!found) {
      if (const void* nul = std::memchr(out + done, 0, n)) {
        first_nul = offset + done + static_cast<size_t>(static_cast<const char*>(nul) - (out + done));
        found = true;
      }
    }
    done += n;
  }
  return true;
}

// Files from this size are read in parts on several threads (ReadWhole), on at most this many.
constexpr size_t kPartedReadBytes = size_t{4} << 20;
constexpr size_t kMaxReadParts = 8;

// pread of one byte at `offset`: 0 at the end of the file (EINTR retried).
ssize_t ProbeAt(int fd, size_t offset) {
  char probe = 0;
  ssize_t n;
  do {
    n = ::pread(fd, &probe, 1, static_cast<off_t>(offset));
  } while (n < 0 && errno == EINTR);
  return n;
}

// Reads the `size` bytes of `fd` from its start into the fresh FileBuffer memory `out`; false
// on a read error, an early end, or bytes after them (a file that grows while read). Each part is backed (PopulateForWriting) and read by its
// own thread, on as many cores as the process may use (at most kMaxReadParts, and no more than
// the file's huge pages): the file's 2 MiB pages shared out evenly, whole, the last part ending
// with the file. Backing fresh memory is the kernel zeroing it and, in a VM, often the host handing
// the pages back, which runs no faster than one core's share when done on one (a 56 MB file's
// pages took 2.6 ms just after another process freed them, 60-90 ms once the host had them
// back, 45 ms on two threads; the copy of the bytes, 13 ms, halves too). Threads that cannot
// be started leave their part to the caller. `first_nul`: as FileBuffer::first_nul, each part
// scanned as it is read (ReadAtScanning).
bool ReadWhole(int fd, char* out, size_t size, size_t& first_nul) {
  first_nul = size;
  const size_t pages = (size + kHugePageBytes - 1) / kHugePageBytes;
  const size_t parts = size >= kPartedReadBytes ? std::min({pages, kMaxReadParts, static_cast<size_t>(UsableCores())}) : 1;
  if (parts <= 1) {
    PopulateForWriting(out, size);
    return ReadAtScanning(fd, out, size, 0, first_nul) && ProbeAt(fd, size) == 0;
  }
  std::vector<size_t> nul(parts, size);  // each part's first NUL
  auto read_part = [fd, out, size, pages, parts, &nul](size_t k) {
    const size_t begin = std::min(size, pages * k / parts * kHugePageBytes);
    const size_t end = std::min(size, pages * (k + 1) / parts * kHugePageBytes);
    PopulateForWriting(out + begin, end - begin);
    return ReadAtScanning(fd, out + begin, end - begin, begin, nul[k]);
  };
  std::vector<char> ok(parts, 0);
  std::vector<std::thread> threads;
  size_t started = 1;
  try {
    threads.reserve(parts - 1);
    for (; started < parts; ++started) threads.emplace_back([&ok, &read_part, started] { ok[started] = read_part(started); });
  } catch (...) {  // no more threads (or no memory for one): the rest on this one, the started joined below
  }
  bool all = read_part(0);
  for (size_t k = started; k < parts; ++k) all = read_part(k) && all;
  for (std::thread& t : threads) t.join();
  for (size_t k = 1; k < started; ++k) all = all && ok[k] != 0;
  first_nul = *std::min_element(nul.begin(), nul.end());
  return all && ProbeAt(fd, size) == 0;
}

}  // namespace

void FileBuffer::Release(size_t offset, size_t length) const {
  if (!source || offset >= size) return;
  static const size_t page = static_cast<size_t>(::sysconf(_SC_PAGESIZE));
  const size_t begin = (offset + page - 1) / page * page;
  const size_t end = std::min(offset + length, size) / page * page;  // never the NUL's page
  if (begin >= end) return;
  const std::lock_guard<std::mutex> lock(source->mutex);
  ReleasePages(bytes.get() + begin, end - begin);
  source->released.emplace_back(begin, end);
}

namespace {

// The file behind `source` is as it was read: the same file (device and inode), size,
// modification time and status-change time (which no one can set back).
bool Unchanged(const FileBuffer::Source& source) {
  struct stat now {};
  const struct stat& then = source.read_as;
  return ::fstat(source.fd, &now) == 0 && now.st_dev == then.st_dev && now.st_ino == then.st_ino &&
         now.st_size == then.st_size && now.st_mtim.tv_sec == then.st_mtim.tv_sec &&
         now.st_mtim.tv_nsec == then.st_mtim.tv_nsec && now.st_ctim.tv_sec == then.st_ctim.tv_sec &&
         now.st_ctim.tv_nsec == then.st_ctim.tv_nsec;
}

}  // namespace

bool FileBuffer::CopyOut(size_t offset, size_t length, char* out) const {
  if (offset > size || length > size - offset) return false;
  if (!source) {
    std::memcpy(out, bytes.get() + offset, length);
    return true;
  }
  // The bytes in memory are copied under the lock, so that none is given back meanwhile; the
  // parts given back are read from the file after it (never from the buffer: that would bring
  // their pages back), without holding up the parse's next Release.
  std::vector<std::pair<size_t, size_t>> released;
  {
    const std::lock_guard<std::mutex> lock(source->mutex);
    if (source->failed) return false;
    for (const auto* ranges : {&source->released, &source->reading}) {
      for (const auto& [begin, end] : *ranges) {
        const size_t from = std::max(begin, offset), to = std::min(end, offset + length);
        if (from < to) released.emplace_back(from, to);
      }
    }
    // Sorted and merged (releases may overlap or repeat): disjoint, in order.
    std::sort(released.begin(), released.end());
    size_t merged = 0;
    for (const auto& range : released) {
      if (merged > 0 && range.first <= released[merged - 1].second) {
        released[merged - 1].second = std::max(released[merged - 1].second, range.second);
      } else {
        released[merged++] = range;
      }
    }
    released.resize(merged);
    size_t at = offset;
    for (const auto& [from, to] : released) {
      std::memcpy(out + (at - offset), bytes.get() + at, from - at);
      at = to;
    }
    std::memcpy(out + (at - offset), bytes.get() + at, offset + length - at);
  }
  bool ok = true;
  for (const auto& [from, to] : released) ok = ok && ReadAt(source->fd, out + (from - offset), to - from, from);
  return ok && (released.empty() || Unchanged(*source));
}

namespace {
constexpr size_t kRestorePieceBytes = size_t{128} << 10;
}  // namespace

bool FileBuffer::Restore(size_t offset, size_t length) const {
  if (!source || offset >= size) return true;
  const size_t last = std::min(size, offset + std::min(length, size - offset));
  auto overlaps = [&](const std::pair<size_t, size_t>& range) { return range.first < last && range.second > offset; };
  // The asked part of each range not in memory is claimed under the lock, and read outside it, so
  // that two workers read their windows at once (one backing fresh pages held the other up).
  std::vector<std::pair<size_t, size_t>> mine;
  {
    std::unique_lock<std::mutex> lock(source->mutex);
    // Bytes that another Restore is reading are not there yet: waited for.
    source->read.wait(lock, [&] { return std::none_of(source->reading.begin(), source->reading.end(), overlaps); });
    if (source->failed) return false;
    std::vector<std::pair<size_t, size_t>>& released = source->released;
    // Room first: out of memory below would leave a part neither in memory nor listed.
    size_t asked = 0;
    for (const auto& range : released) asked += overlaps(range) ? 1 : 0;
    if (asked == 0) return true;
    released.reserve(released.size() + 2 * asked);
    mine.reserve(asked);
    source->reading.reserve(source->reading.size() + asked);
    for (size_t i = 0; i < released.size();) {
      const auto [begin, end] = released[i];
      if (!overlaps(released[i])) {
        ++i;
        continue;
      }
      const size_t from = std::max(begin, offset), to = std::min(end, last);
      mine.emplace_back(from, to);
      released[i] = released.back();
      released.pop_back();
      // What lies outside the asked part stays (passed over when the loop reaches it).
      if (begin < from) released.emplace_back(begin, from);
      if (to < end) released.emplace_back(to, end);
    }
    source->reading.insert(source->reading.end(), mine.begin(), mine.end());
  }
  // Whatever happens below, the parts stop being read and the waiting are woken.
  struct Done {
    FileBuffer::Source* source;
    ~Done() { source->read.notify_all(); }
  };
  const Done done{source.get()};
  bool ok = true;
  for (const auto& [from, to] : mine) {
    // Backed first (a page fault per 4 KiB page inside the read cost more than the read: 6.6
    // against 4.0 ms for 8 MB), then read in pieces that the copy leaves in the cache (3.3 ms).
    PopulateForWriting(bytes.get() + from, to - from);
    for (size_t at = from; at < to && ok; at += kRestorePieceBytes) {
      ok = ReadAt(source->fd, bytes.get() + at, std::min(kRestorePieceBytes, to - at), at);
    }
  }
  ok = ok && Unchanged(*source);
  const std::lock_guard<std::mutex> lock(source->mutex);  // released before `done` wakes the waiting
  std::vector<std::pair<size_t, size_t>>& reading = source->reading;
  for (const auto& range : mine) reading.erase(std::find(reading.begin(), reading.end(), range));
  if (!ok) source->failed = true;
  return ok;
}

namespace {

// A releasable buffer of `path` when it is a regular file of at least kReleasableFileBytes within
// the limit, its bytes read in by read(fd, out, source, size) (false for a file that does not
// give them as its size says); otherwise nothing, for the caller to read as ReadFileBuffer does.
template <class Read>
std::optional<FileBuffer> OpenReleasable(const std::string& path, uint64_t max_bytes, Read&& read) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  std::unique_ptr<FileBuffer::Source, FileBuffer::SourceDeleter> source(new FileBuffer::Source);
  source->fd = fd;
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || static_cast<uint64_t>(st.st_size) < kReleasableFileBytes ||
      static_cast<uint64_t>(st.st_size) > max_bytes) {
    return std::nullopt;
  }
  const auto size = static_cast<size_t>(st.st_size);
  FileBuffer out = AllocateFileBuffer(size);
  if (!read(fd, out, *source, size)) return std::nullopt;
  out.size = size;  // the mapping's zero pages hold the NUL
  source->read_as = st;
  out.source = std::move(source);
  return out;
}

}  // namespace

std::optional<FileBuffer> ReadReleasableFileBuffer(const std::string& path, uint64_t max_bytes, Diagnostics& diagnostics) {
  // A file that grows while read is read as ReadFileBuffer does.
  std::optional<FileBuffer> out = OpenReleasable(path, max_bytes, [](int fd, FileBuffer& buffer, FileBuffer::Source&, size_t size) {
    buffer.loaded = size;
    return ReadWhole(fd, buffer.bytes.get(), size, buffer.first_nul);
  });
  return out ? std::move(out) : ReadFileBuffer(path, max_bytes, diagnostics);
}

std::optional<FileBuffer> ReadLazyFileBuffer(const std::string& path, uint64_t max_bytes, size_t head, Diagnostics& diagnostics) {
  // The head read and scanned as ReadWhole reads a part; a file found shorter than its size is
  // read as ReadFileBuffer does. One that changes later fails a Restore (Unchanged).
  std::optional<FileBuffer> out =
      OpenReleasable(path, max_bytes, [head](int fd, FileBuffer& buffer, FileBuffer::Source& source, size_t size) {
        const size_t loaded = std::min(size, head);
        PopulateForWriting(buffer.bytes.get(), loaded);
        buffer.first_nul = size;
        if (!ReadAtScanning(fd, buffer.bytes.get(), loaded, 0, buffer.first_nul) || (loaded == size && ProbeAt(fd, size) != 0)) {
          return false;
        }
        buffer.loaded = loaded;
        if (loaded < size) source.released.emplace_back(loaded, size);
        return true;
      });
  return out ? std::move(out) : ReadFileBuffer(path, max_bytes, diagnostics);
}

std::optional<FileBuffer> ReadFileBuffer(const std::string& path, uint64_t max_bytes, Diagnostics& diagnostics) {
  std::error_code ec;
  const bool regular = std::filesystem::is_regular_file(path, ec);
  const uint64_t size = regular ? std::filesystem::file_size(path, ec) : 0;
  if (regular && !ec && size > 0 && size <= max_bytes) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd >= 0) {
      struct Closer {
        int fd;
        ~Closer() { ::close(fd); }
      } closer{fd};  // closed when out of memory too
      FileBuffer out = AllocateFileBuffer(static_cast<size_t>(size));
      // A file that grows while read is read as ReadFileBytes does.
      if (ReadWhole(fd, out.bytes.get(), static_cast<size_t>(size), out.first_nul)) {
        out.size = static_cast<size_t>(size);  // the mapping's zero pages hold the NUL
        out.loaded = out.size;
        return out;
      }
    }
  }
  std::optional<std::string> bytes = ReadFileBytes(path, max_bytes, diagnostics);
  if (!bytes) return std::nullopt;
  FileBuffer out = AllocateFileBuffer(bytes->size());
  PopulateForWriting(out.bytes.get(), bytes->size());
  std::memcpy(out.bytes.get(), bytes->data(), bytes->size());
  out.size = bytes->size();
  out.loaded = out.size;
  const void* nul = std::memchr(out.bytes.get(), 0, out.size);
  out.first_nul = nul ? static_cast<size_t>(static_cast<const char*>(nul) - out.bytes.get()) : out.size;
  return out;
}

bool WriteFileBytes(const std::string& path, std::string_view bytes, Diagnostics& diagnostics) {
  OutputGroup group;
  OutputFile* file = group.transaction().Open(path, diagnostics);
  // Finished at once: a long OBJ sequence must not hold one descriptor per frame.
  return file && file->Write(bytes, diagnostics) && file->Finish(diagnostics) && group.Commit(diagnostics);
}

}  // namespace mocap
