// SPDX-License-Identifier: MIT
// A large file's text is read in as the parse asks for it (BvhParseOptions::text_loaded_end, a
// FileBuffer of ReadLazyFileBuffer). Here the text is given to the parser as such a buffer would
// give it, but stricter: only its head at first, each part copied in when asked for and made
// filler again, to the byte, once told read. The filler reads as clean rows of one value (a file
// gives zeros, which the clean row reader never takes), so that a read of text not asked for
// changes the document instead of only costing time. The document and every diagnostic must be those of the
// whole text in memory, for clean files, every shared file, each way a row can go wrong at the
// edges of the windows and shares, NUL bytes, headers longer than the head, lines longer than a
// window, and a file that changes while it is read.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <mutex>
#include <string>
#include <vector>

#include "mocap/formats/bvh.h"
#include "test_data.h"

namespace mocap::formats {
namespace {

constexpr const char* kHeader =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "\tOFFSET 0 0 0\n"
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "\tJOINT Chest\n"
    "\t{\n"
    "\t\tOFFSET 0 5 0\n"
    "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
    "\t\tEnd Site\n"
    "\t\t{\n"
    "\t\t\tOFFSET 0 3 0\n"
    "\t\t}\n"
    "\t}\n"
    "}\n"
    "MOTION\n";

// Row r: 9 values of assorted forms, all clean (about 60 bytes).
std::string Row(int r) {
  uint32_t state = 2654435761u * static_cast<uint32_t>(r + 1);
  std::string row;
  for (int k = 0; k < 9; ++k) {
    state = state * 1664525u + 1013904223u;
    const int v = static_cast<int>(state >> 8) % 200000 - 100000;
    if (k) row += ' ';
    row += (state >> 4) % 2 ? std::to_string(v) : std::to_string(v / 1000) + "." + std::to_string(std::abs(v) % 1000);
  }
  return row;
}

std::vector<std::string> Rows(int count) {
  std::vector<std::string> rows;
  for (int r = 0; r < count; ++r) rows.push_back(Row(r));
  return rows;
}

std::string Document(const std::vector<std::string>& rows, const char* newline = "\n") {
  std::string out = std::string(kHeader) + "Frames: " + std::to_string(rows.size()) + "\nFrame Time: 0.0083333\n";
  for (const std::string& row : rows) out += row + newline;
  return out;
}

struct Lazily {
  size_t head = 4096;
  int threads = 2;
  ClipFrames rows = ClipFrames::kAll;
  int fail_after = -1;  // the text_needed call from which the "file" gives no more bytes
  bool fail_once = false;  // ... only that call fails, the later ones read
};

void Fill(char* out, size_t offset, size_t length) {
  static constexpr char kFiller[] = "7 \n";
  for (size_t i = 0; i < length; ++i) out[i] = kFiller[(offset + i) % 3];
}

// `text` as a lazy buffer gives it (see the file comment); also counts the bytes asked for.
ParseResult<BvhDocument> ParseLazily(const std::string& text, const Lazily& how, size_t* asked = nullptr) {
  std::string memory(text.size(), '\0');
  Fill(memory.data(), 0, memory.size());
  const size_t head = std::min(how.head, text.size());
  std::memcpy(memory.data(), text.data(), head);
  std::mutex mutex;
  std::atomic<int> calls{0};
  size_t total = 0;
  BvhParseOptions options;
  options.threads = how.threads;
  options.rows = how.rows;
  options.text_loaded_end = head;
  options.text_needed = [&](size_t begin, size_t end) {
    const std::lock_guard<std::mutex> lock(mutex);
    const int call = calls++;
    if (how.fail_after >= 0 && (how.fail_once ? call == how.fail_after : call >= how.fail_after)) return false;
    end = std::min(end, text.size());
    if (begin < end) {
      std::memcpy(memory.data() + begin, text.data() + begin, end - begin);
      total += end - begin;
    }
    return true;
  };
  options.text_read = [&](size_t begin, size_t end) {
    const std::lock_guard<std::mutex> lock(mutex);
    Fill(memory.data() + begin, begin, std::min(end, text.size()) - begin);
  };
  ParseResult<BvhDocument> result = ParseBvh(memory, "t.bvh", options);
  if (asked) *asked = total;
  return result;
}

ParseResult<BvhDocument> ParseWhole(const std::string& text, int threads, ClipFrames rows) {
  BvhParseOptions options;
  options.threads = threads;
  options.rows = rows;
  return ParseBvh(text, "t.bvh", options);
}

// The lazy parse gives the whole text's document (bit for bit) and diagnostics.
void ExpectSameAsWhole(const std::string& text, const Lazily& how, const std::string& what) {
  const auto whole = ParseWhole(text, how.threads, how.rows);
  const auto lazy = ParseLazily(text, how);
  const std::string label = what + " (head " + std::to_string(how.head) + ", " + std::to_string(how.threads) + " threads" +
                            (how.rows == ClipFrames::kFirst ? ", first row)" : ")");
  EXPECT_EQ(lazy.diagnostics.FormatAll(), whole.diagnostics.FormatAll()) << label;
  ASSERT_EQ(lazy.ok(), whole.ok()) << label;
  if (!whole.ok()) return;
  const BvhDocument& a = *lazy.value;
  const BvhDocument& b = *whole.value;
  EXPECT_EQ(WriteBvh(a), WriteBvh(b)) << label;
  EXPECT_EQ(a.frame_count, b.frame_count) << label;
  ASSERT_EQ(a.motion.size(), b.motion.size()) << label;
  if (!a.motion.empty()) EXPECT_EQ(std::memcmp(a.motion.data(), b.motion.data(), a.motion.size() * sizeof(double)), 0) << label;
  EXPECT_EQ(a.first_huge_frame, b.first_huge_frame) << label;
  EXPECT_EQ(a.first_huge_value, b.first_huge_value) << label;
}

void ExpectSameEveryWay(const std::string& text, const std::string& what) {
  for (const ClipFrames rows : {ClipFrames::kAll, ClipFrames::kFirst}) {
    for (const int threads : {1, 2, 3}) {
      for (const size_t head : {size_t{400}, size_t{4096}, size_t{1} << 20}) {
        ExpectSameAsWhole(text, {head, threads, rows, -1}, what);
      }
    }
  }
}

// 40 000 rows (about 2.3 MB): each of two shares is more than one 1 MiB window.
constexpr int kRows = 40000;

// The row whose line holds byte `offset` of the rows.
int RowAtByte(const std::vector<std::string>& rows, size_t offset) {
  size_t at = 0;
  for (int r = 0; r < static_cast<int>(rows.size()); ++r) {
    at += rows[static_cast<size_t>(r)].size() + 1;
    if (at > offset) return r;
  }
  return static_cast<int>(rows.size()) - 1;
}

TEST(BvhLazy, CleanRowsAndLineEndings) {
  const auto rows = Rows(kRows);
  ExpectSameEveryWay(Document(rows), "clean");
  ExpectSameEveryWay(Document(rows, "\r\n"), "CRLF");
  ExpectSameEveryWay(Document(rows, "\r"), "CR only");
  std::string blank = Document(rows, "\n\n \t\n");
  ExpectSameEveryWay(blank, "blank lines");
  std::string unfinished = Document(rows);
  unfinished.pop_back();
  ExpectSameEveryWay(unfinished, "no final newline");
  ExpectSameEveryWay(Document(rows) + "1 2 3", "last row short");
  const auto clean = ParseLazily(Document(rows), {});
  ASSERT_TRUE(clean.ok()) << clean.diagnostics.FormatAll();
  EXPECT_EQ(clean.value->frame_count, kRows);
  // None of these is parsed again whole: each byte asked for once, but for the end (read first)
  // and the spans where shares are cut.
  for (const std::string& text : {Document(rows), Document(rows, "\r\n"), Document(rows, "\r"), blank}) {
    for (const ClipFrames frames : {ClipFrames::kAll, ClipFrames::kFirst}) {
      size_t asked = 0;
      ASSERT_TRUE(ParseLazily(text, {4096, 2, frames}, &asked).ok());
      EXPECT_LE(asked, text.size() + (size_t{256} << 10)) << text.substr(text.size() - 8) << (frames == ClipFrames::kFirst);
    }
  }
}

// Each way a row can go wrong, at the edges of the 1 MiB windows (from each share's start) and
// of the shares, and at the ends.
TEST(BvhLazy, EveryRowProblemAtWindowAndShareEdges) {
  const auto rows = Rows(kRows);
  size_t bytes = 0;
  for (const std::string& r : rows) bytes += r.size() + 1;
  std::vector<int> at = {0, kRows - 1};
  for (const size_t offset : {size_t{1} << 20, bytes / 2, bytes / 2 + (size_t{1} << 20), bytes / 3, 2 * bytes / 3}) {
    const int r = RowAtByte(rows, offset);
    for (const int d : {-1, 0}) at.push_back(std::clamp(r + d, 0, kRows - 1));
  }
  const struct {
    const char* what;
    std::string row;
  } cases[] = {
      {"bad number", "1 2 3 4 x5 6 7 8 9"},
      {"leading plus", "+1 2 3 4 5 6 7 8 +9"},
      {"non-finite", "1 2 3 4 5 6 7 8 1e999"},
      {"short row", "1 2 3 4 5 6 7 8"},
      {"long row", "1 2 3 4 5 6 7 8 9 10"},
      {"row over two lines", "1 2 3 4 5\n6 7 8 9"},
      {"second hierarchy", std::string(kHeader) + "Frames: 1\nFrame Time: 0.1"},
      {"nul byte", std::string("1 2 3 4 5 6 7 8 \0", 17)},
      {"huge value", "1 2 3 4e300 5 6 7 8 9"},
  };
  for (const auto& c : cases) {
    for (const int r : at) {
      std::vector<std::string> changed = rows;
      changed[static_cast<size_t>(r)] = c.row;
      const std::string text = Document(changed);
      for (const ClipFrames frames : {ClipFrames::kAll, ClipFrames::kFirst}) {
        for (const int threads : {2, 3}) {
          ExpectSameAsWhole(text, {4096, threads, frames, -1}, std::string(c.what) + " at row " + std::to_string(r));
        }
      }
    }
  }
}

// NUL bytes anywhere, the end's padding (short, and longer than the end read at first), a
// header longer than the head and one that ends exactly at it, comments, a BOM, no rows.
TEST(BvhLazy, NulBytesHeadersAndPadding) {
  const auto rows = Rows(kRows);
  const std::string clean = Document(rows);
  for (const size_t nul : {size_t{10}, size_t{300}, clean.size() / 2, clean.size() - 2}) {
    std::string text = clean;
    text[nul] = '\0';
    ExpectSameEveryWay(text, "NUL at " + std::to_string(nul));
  }
  ExpectSameEveryWay(clean + std::string(100, '\0'), "short padding");
  ExpectSameEveryWay(clean + std::string(size_t{200} << 10, '\0'), "long padding");
  std::string both = clean + std::string(1000, '\0');
  both[clean.size() / 3] = '\0';
  ExpectSameEveryWay(both, "padding and a NUL");
  ExpectSameEveryWay(std::string(std::string("\xEF\xBB\xBF")) + clean, "BOM");
  std::string commented = clean;
  commented.insert(commented.find("ROOT"), "# a comment\n");
  ExpectSameEveryWay(commented, "comment");
  // A header past the head: a long joint name, and the head ending at each byte around the
  // Frame Time line's end.
  std::string long_name = clean;
  long_name.replace(long_name.find("Chest"), 5, std::string(3000, 'C'));
  ExpectSameEveryWay(long_name, "long joint name");
  const size_t rows_start = clean.find("0.0083333\n") + 10;
  for (size_t head = rows_start - 12; head <= rows_start + 2; ++head) {
    for (const ClipFrames frames : {ClipFrames::kAll, ClipFrames::kFirst}) {
      ExpectSameAsWhole(clean, {head, 2, frames, -1}, "head at " + std::to_string(head));
    }
  }
  ExpectSameEveryWay(std::string(kHeader) + "Frames: 0\nFrame Time: 0.1\n" + std::string(size_t{300} << 10, '\n'),
                     "no rows, many blank lines");
  ExpectSameEveryWay(std::string(kHeader) + "Frames: 0\nFrame Time: 0.1\n" + std::string(size_t{300} << 10, ' ') + "7",
                     "a value after many spaces");
}

// A line longer than a window (spaces inside a row, and a row of one value padded far), and a
// share cut that falls in it.
TEST(BvhLazy, LinesLongerThanAWindow) {
  auto rows = Rows(kRows);
  for (const int r : {10, kRows / 2, kRows / 2 + 1, kRows - 2}) {
    rows[static_cast<size_t>(r)] = "1 2 3 4" + std::string(size_t{3} << 20, ' ') + "5 6 7 8 9";
  }
  ExpectSameEveryWay(Document(rows), "3 MiB rows");
  rows[static_cast<size_t>(kRows / 2)] += std::string(size_t{2} << 20, '\t');
  ExpectSameEveryWay(Document(rows), "trailing tabs");
}

// The text stops being had part-way through (the file changed or could not be read): an I/O
// error, whichever call it is, never a document made of what could not be read.
TEST(BvhLazy, ATextThatCannotBeReadInIsAnError) {
  const std::string text = Document(Rows(kRows));
  size_t asked = 0;
  const auto all = ParseLazily(text, {}, &asked);
  ASSERT_TRUE(all.ok());
  // Each byte asked for once, but for the end (read first) and the spans where shares are cut.
  EXPECT_GE(asked + 4096, text.size());
  EXPECT_LE(asked, text.size() + (size_t{256} << 10));
  for (const int fail_after : {0, 1, 2, 3, 5, 8}) {
    for (const ClipFrames frames : {ClipFrames::kAll, ClipFrames::kFirst}) {
      const auto r = ParseLazily(text, {4096, 2, frames, fail_after});
      EXPECT_FALSE(r.ok()) << fail_after;
      EXPECT_TRUE(r.diagnostics.HasErrors()) << fail_after;
      EXPECT_NE(r.diagnostics.FormatAll().find("changed while it was read"), std::string::npos) << r.diagnostics.FormatAll();
      // A read that fails once (the attempt stops there) and then succeeds: the parse again of
      // all of the text gives the whole text's document.
      ExpectSameAsWhole(text, {4096, 2, frames, fail_after, true}, "failed once at call " + std::to_string(fail_after));
    }
  }
}

TEST(BvhLazy, EverySharedFileIsTheWholeTextsDocument) {
  MOCAP_REQUIRE_SHARED();
  const auto files = test::FilesWithExtension(test::SharedData() / "bvh", ".bvh");
  ASSERT_FALSE(files.empty());
  for (const std::filesystem::path& path : files) {
    const std::string text = test::ReadText(path);
    for (const ClipFrames frames : {ClipFrames::kAll, ClipFrames::kFirst}) {
      for (const int threads : {1, 2}) {
        ExpectSameAsWhole(text, {4096, threads, frames, -1}, path.filename().string());
      }
    }
  }
}

}  // namespace
}  // namespace mocap::formats
