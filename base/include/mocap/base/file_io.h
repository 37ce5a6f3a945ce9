// SPDX-License-Identifier: MIT
// Whole-file reads and writes that report failures as diagnostics (kIo, kLimitExceeded).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "mocap/base/diagnostics.h"
#include "mocap/base/huge_pages.h"

namespace mocap {

// Reads a whole file into memory; a diagnostic (kIo/kLimitExceeded) on failure.
std::optional<std::string> ReadFileBytes(const std::string& path, uint64_t max_bytes, Diagnostics& diagnostics);

// A whole file's bytes in one buffer of its size (and a terminating NUL, not counted), for
// inputs that are read once and parsed through a view. The memory is an anonymous mapping.
struct FileBuffer {
  struct Unmap {
    size_t length;  // of the mapping
    void operator()(char* p) const;
  };
  struct Source;  // a releasable buffer's file and the parts given back
  struct SourceDeleter {
    void operator()(Source* source) const;
  };
  std::unique_ptr<char, Unmap> bytes;
  size_t size = 0;
  std::unique_ptr<Source, SourceDeleter> source;  // set by ReadReleasableFileBuffer
  // The offset of the first NUL byte among the `size` bytes, `size` when there is none: found
  // as the bytes are read, each piece scanned while it is still in the core's cache (a text
  // parser that rejects NUL bytes need not scan the whole text again, on one core, from memory).
  // Of the bytes read in at once (`loaded`) only.
  size_t first_nul = 0;
  // The bytes before this offset were read in at once: all of them (the size) but for a buffer
  // of ReadLazyFileBuffer, whose later bytes are read in by Restore.
  size_t loaded = 0;
  std::string_view view() const { return {bytes.get(), size}; }

  // For a releasable buffer (else nothing): gives back the memory of the whole pages inside
  // [offset, offset + length), whose bytes read as zeros until restored. Safe on several threads.
  void Release(size_t offset, size_t length) const;
  // Reads back from the file whatever of [offset, offset + length) was given back (or, in a lazy
  // buffer, not yet read). False when the file no longer gives those bytes (it was cut short, a
  // read failed, or it changed since it was read, as CopyOut tells); true for a buffer that is
  // not releasable. Once a read has failed or found the file changed, every later Restore and
  // CopyOut is false. Safe on several threads.
  bool Restore(size_t offset, size_t length) const;
  // Copies [offset, offset + length) (within the size) to `out`: the bytes in memory, or from the
  // file where they were given back, so that a second reader (a hash) needs no part of the buffer
  // kept for it. False when the file no longer gives those bytes or has changed since it was
  // read (another file there, or its size, modification or status-change time), as for Restore.
  bool CopyOut(size_t offset, size_t length, char* out) const;
};
// ReadFileBytes into a FileBuffer, read straight into place (no zero-fill pass, no copy through
// a second buffer as a std::string needs) and in huge pages where the kernel gives them: a page
// fault per 4 KiB page costs more than the read (reading and scanning a 56 MB BVH once took
// 130-190 ms in 4 KiB pages, 20 ms in huge pages, on a 2-core VM). From 4 MiB, in parts of
// whole huge pages (the file's pages shared out evenly) on as many threads as the process has
// cores (at most 8, and no more than the pages), each backing and reading its own: the kernel's
// zeroing of fresh pages (in a VM, often the host handing them back) and the copy run on every
// core instead of one. Anything but a regular, non-empty file within the limit (a pipe, an error, a file that changes while read) goes
// through ReadFileBytes, with its diagnostics.
std::optional<FileBuffer> ReadFileBuffer(const std::string& path, uint64_t max_bytes, Diagnostics& diagnostics);
// ReadFileBuffer that keeps the file open, for a reader that goes through the bytes in order and
// gives each part back once read (FileBuffer::Release), restoring a part in the rare case that
// it reads it again (Restore): the bytes and what is parsed from them are then not both in
// memory whole. Regular files of at least kReleasableFileBytes; anything else as ReadFileBuffer
// (not releasable). 4 MiB: from about 10 MB, a BVH's text beside its rows (as many bytes again,
// or more) is more than the memory bound of `convert` allows (1.5x the input and 16 MiB).
inline constexpr uint64_t kReleasableFileBytes = uint64_t{4} << 20;
std::optional<FileBuffer> ReadReleasableFileBuffer(const std::string& path, uint64_t max_bytes, Diagnostics& diagnostics);
// ReadReleasableFileBuffer that reads only the first `head` bytes (FileBuffer::loaded): the rest
// is as if given back from the start, read in by Restore as the reader asks for each part, for a
// reader that asks before it reads (BvhParseOptions::text_loaded_end). Each part is then read
// into memory just given back by the part before, still in the cache and backed, instead of all
// of a large file into fresh memory first (132 MB into fresh pages took 200-250 ms on this
// project's 2-core VM, and 22-27 ms a 2 MiB window at a time, each given back once read).
// first_nul is that of the head alone. Regular files of at least kReleasableFileBytes; anything
// else as ReadFileBuffer (all loaded, not releasable).
std::optional<FileBuffer> ReadLazyFileBuffer(const std::string& path, uint64_t max_bytes, size_t head, Diagnostics& diagnostics);

// The text behind a reader, told to `told(begin, end)` for a parser whose caller gives that
// memory back (FileBuffer::Release); `told` may be empty. Told up to each 2 MiB boundary of the
// offsets as the reader passes it: a FileBuffer starts on a huge page, so each part told after
// the first is whole huge pages, which the kernel gives back without splitting them (1 MiB
// parts made `convert` of a 56 MB BVH 15% slower), and less than 2 MiB of read text is held at
// any time (4 MiB parts, told once a part was whole, kept two shares of a 12 MB BVH 8 MiB above
// the bound at their ends).
class TextTrail {
 public:
  TextTrail(const std::function<void(size_t, size_t)>& told, size_t begin) : told_(told), begin_(begin) {}
  // The text before `offset` is read.
  void Advance(size_t offset) {
    const size_t boundary = offset & ~(kHugePage - 1);
    if (told_ && boundary > begin_) {
      told_(begin_, boundary);
      begin_ = boundary;
    }
  }
  // The reader is through: the text before `offset` is read, to the end.
  void Finish(size_t offset) {
    if (told_ && offset > begin_) {
      told_(begin_, offset);
      begin_ = offset;
    }
  }

 private:
  static constexpr size_t kHugePage = kHugePageBytes;
  const std::function<void(size_t, size_t)>& told_;
  size_t begin_;
};

// Writes `bytes` to `path` as one output of the current OutputTransaction (atomic_output.h), or
// atomically on its own when none is current; a kIo diagnostic on failure.
bool WriteFileBytes(const std::string& path, std::string_view bytes, Diagnostics& diagnostics);

}  // namespace mocap
