// SPDX-License-Identifier: MIT
// The motion rows of a large BVH are read on several threads (BvhParseOptions::threads). The
// document and every diagnostic must be those of one thread, for clean files and for each way
// a row can go wrong wherever it falls (each thread's share, the cut between them, the end).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include "mocap/base/file_io.h"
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

constexpr int kRows = 12000;  // about 700 KB of rows: past the parallel threshold (256 KiB)

// Row r of the generated motion: 9 values of assorted forms (integers, decimals, exponents,
// more digits than a double holds), all clean.
std::string Row(int r) {
  uint32_t state = 2654435761u * static_cast<uint32_t>(r + 1);
  std::string row;
  for (int k = 0; k < 9; ++k) {
    state = state * 1664525u + 1013904223u;
    const int v = static_cast<int>(state >> 8) % 200000 - 100000;
    if (k) row += ' ';
    switch ((state >> 4) % 4) {
      case 0: row += std::to_string(v); break;
      case 1: row += std::to_string(v / 1000) + "." + std::to_string(std::abs(v) % 1000); break;
      case 2: row += std::to_string(v) + "e-3"; break;
      default: row += "0." + std::to_string(std::abs(v)) + "123456789012345678"; break;
    }
  }
  return row;
}

std::string Lines(int first, int last, const char* newline = "\n") {
  std::string out;
  for (int r = first; r < last; ++r) out += Row(r) + newline;
  return out;
}

std::string Document(const std::string& rows, int declared = kRows) {
  return std::string(kHeader) + "Frames: " + std::to_string(declared) + "\nFrame Time: 0.0083333\n" + rows;
}

ParseResult<BvhDocument> ParseWith(const std::string& text, int threads, ClipFrames rows = ClipFrames::kAll) {
  BvhParseOptions options;
  options.threads = threads;
  options.rows = rows;
  return ParseBvh(text, "t.bvh", options);
}

// The same with the first row alone stored (`info`, `validate`): the row, the count and what
// is noted of huge values.
void ExpectSameFirstRowOnEveryThreadCount(const std::string& text, const std::string& what) {
  const auto one = ParseWith(text, 1, ClipFrames::kFirst);
  for (int threads : {2, 3, 4}) {
    const auto many = ParseWith(text, threads, ClipFrames::kFirst);
    EXPECT_EQ(many.diagnostics.FormatAll(), one.diagnostics.FormatAll()) << what << ", first row, " << threads << " threads";
    EXPECT_EQ(many.ok(), one.ok()) << what;
    if (!many.ok() || !one.ok()) continue;
    EXPECT_EQ(many.value->frame_count, one.value->frame_count) << what;
    EXPECT_EQ(many.value->motion, one.value->motion) << what << ", first row, " << threads << " threads";
    EXPECT_EQ(many.value->first_huge_frame, one.value->first_huge_frame) << what << ", " << threads << " threads";
    EXPECT_EQ(many.value->first_huge_value, one.value->first_huge_value) << what << ", " << threads << " threads";
  }
}

// `text` parsed on 2, 3 and 4 threads gives one thread's document, bit for bit, and the same
// diagnostics (text, locations). Returns the one-thread result for further checks.
ParseResult<BvhDocument> ExpectSameOnEveryThreadCount(const std::string& text, const std::string& what) {
  ExpectSameFirstRowOnEveryThreadCount(text, what);
  auto one = ParseWith(text, 1);
  for (int threads : {2, 3, 4}) {
    const auto many = ParseWith(text, threads);
    EXPECT_EQ(many.diagnostics.FormatAll(), one.diagnostics.FormatAll()) << what << ", " << threads << " threads";
    EXPECT_EQ(many.ok(), one.ok()) << what;
    if (!many.ok() || !one.ok()) continue;
    EXPECT_EQ(many.value->frame_count, one.value->frame_count) << what;
    EXPECT_EQ(many.value->motion.size(), one.value->motion.size()) << what << ", " << threads << " threads";
    if (many.value->motion.size() != one.value->motion.size()) continue;
    EXPECT_EQ(std::memcmp(many.value->motion.data(), one.value->motion.data(), one.value->motion.size() * sizeof(double)), 0)
        << what << ", " << threads << " threads";
  }
  return one;
}

TEST(BvhParallel, CleanRowsAreTheOneThreadDocument) {
  const auto r = ExpectSameOnEveryThreadCount(Document(Lines(0, kRows)), "clean");
  ASSERT_TRUE(r.ok()) << r.diagnostics.FormatAll();
  EXPECT_EQ(r.value->frame_count, kRows);
  EXPECT_TRUE(r.diagnostics.empty()) << r.diagnostics.FormatAll();
  // Spot values against their text, read independently of the parser.
  for (int row : {0, kRows / 2, kRows - 1}) {
    const std::string text = Row(row);
    const double first = std::strtod(text.c_str(), nullptr);
    EXPECT_EQ(r.value->motion[static_cast<size_t>(row) * 9], first) << text;
  }
}

TEST(BvhParallel, LineEndingsBlankLinesAndSpacing) {
  ExpectSameOnEveryThreadCount(Document(Lines(0, kRows, "\r\n")), "CRLF");
  ExpectSameOnEveryThreadCount(Document(Lines(0, kRows, "\r")), "CR only");
  std::string spaced = Lines(0, kRows / 2) + "\n\n  \t\n" + Lines(kRows / 2, kRows - 7, "  \t\n") + "\n\n" +
                       Lines(kRows - 7, kRows, "\n\n");
  const auto r = ExpectSameOnEveryThreadCount(Document(spaced), "blank lines and trailing space");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.value->frame_count, kRows);
  const std::string no_final_newline = Lines(0, kRows);
  ExpectSameOnEveryThreadCount(Document(no_final_newline.substr(0, no_final_newline.size() - 1)), "no final newline");
}

// A row that only the serial reader may judge, placed at several points of the file: each
// thread's share starts somewhere in these.
TEST(BvhParallel, EveryRowProblemIsReportedAsOnOneThread) {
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
      {"no space between values", "1 2 3 4 5 6 7 8-9"},
      {"second hierarchy", std::string(kHeader) + "Frames: 1\nFrame Time: 0.1"},
      {"nul byte", std::string("1 2 3 4 5 6 7 8 \0", 17)},
  };
  for (const auto& c : cases) {
    for (int at : {1, kRows / 3, kRows / 2, kRows / 2 + 1, 2 * kRows / 3, kRows - 1}) {
      const std::string rows = Lines(0, at) + c.row + "\n" + Lines(at + 1, kRows);
      const auto r = ExpectSameOnEveryThreadCount(Document(rows), std::string(c.what) + " at row " + std::to_string(at));
      if (std::string(c.what) == "leading plus") {
        EXPECT_TRUE(r.ok()) << r.diagnostics.FormatAll();
      } else {
        EXPECT_FALSE(r.diagnostics.empty()) << c.what;
      }
    }
  }
}

// A file's reader passes the NUL its read found (BvhParseOptions::text_first_nul): the parse
// must say what it says when it scans the text itself, for NULs in the header, in each part of
// a file read on several threads, in the end's padding alone, and in both.
TEST(BvhParallel, NulBytesFoundByTheFileReadAreReportedAsByTheParser) {
  const std::filesystem::path dir = test::TempDir("bvh_first_nul");
  const std::string path = (dir / "nul.bvh").string();
  const std::string clean = Document(Lines(0, 80000), 80000);  // past 4 MiB: read in parts
  ASSERT_GT(clean.size(), size_t{4} << 20);
  const size_t header = clean.find("Chest");
  const size_t late = clean.size() - 1000;  // in the last part
  struct Case {
    const char* what;
    std::vector<size_t> nuls;
    size_t padding;
  };
  const Case cases[] = {{"none", {}, 0},          {"in the header", {header}, 0},       {"in the first part", {clean.size() / 4}, 0},
                        {"in the last part", {late}, 0}, {"padding only", {}, 100},        {"padding and a late one", {late}, 5000},
                        {"two", {late, clean.size() / 3}, 0}};
  for (const Case& c : cases) {
    std::string text = clean;
    for (const size_t at : c.nuls) text[at] = '\0';
    text += std::string(c.padding, '\0');
    Diagnostics d;
    ASSERT_TRUE(WriteFileBytes(path, text, d));
    const auto bytes = ReadFileBuffer(path, uint64_t{1} << 30, d);
    ASSERT_TRUE(bytes) << d.FormatAll();
    for (const ClipFrames rows : {ClipFrames::kAll, ClipFrames::kFirst}) {
      BvhParseOptions scanning;
      scanning.rows = rows;
      BvhParseOptions told = scanning;
      told.text_first_nul = bytes->first_nul;
      const auto by_parser = ParseBvh(bytes->view(), path, scanning);
      const auto by_read = ParseBvh(bytes->view(), path, told);
      EXPECT_EQ(by_read.ok(), by_parser.ok()) << c.what;
      EXPECT_EQ(by_read.diagnostics.FormatAll(), by_parser.diagnostics.FormatAll()) << c.what;
      EXPECT_EQ(by_parser.ok(), c.nuls.empty()) << c.what << ": " << by_parser.diagnostics.FormatAll();
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(BvhParallel, TheLastRowCutShortAndTheFrameCount) {
  const std::string rows = Lines(0, kRows);
  const auto cut = ExpectSameOnEveryThreadCount(Document(rows + "1 2 3 4"), "last row short");
  ASSERT_TRUE(cut.ok());
  EXPECT_EQ(cut.value->frame_count, kRows);
  ExpectSameOnEveryThreadCount(Document(rows + "1 2 3 4 5 6 7 8 -"), "last row cut in a number");
  ExpectSameOnEveryThreadCount(Document(rows, kRows - 100), "more rows than declared");
  ExpectSameOnEveryThreadCount(Document(rows, kRows * 3), "fewer rows than declared");
  Limits limits;
  limits.max_frames = kRows - 1;
  BvhParseOptions options;
  options.limits = limits;
  options.threads = 2;
  const auto limited = ParseBvh(Document(rows, kRows - 1), "t.bvh", options);
  options.threads = 1;
  const auto limited_one = ParseBvh(Document(rows, kRows - 1), "t.bvh", options);
  EXPECT_FALSE(limited.ok());
  EXPECT_EQ(limited.diagnostics.FormatAll(), limited_one.diagnostics.FormatAll());
}

// A later share's rows are moved behind the first share's in 4 MiB windows, each given back once
// moved: 160 000 rows (11.5 MB of values, the second share's more than one window) are one
// thread's document, as declared and with more rows than declared (moved whole, no room).
TEST(BvhParallel, LargeSharesAreMovedWindowByWindow) {
  constexpr int kMany = 160000;
  const std::string rows = Lines(0, kMany);
  for (int declared : {kMany, kMany / 2}) {
    const std::string text = Document(rows, declared);
    const auto one = ParseWith(text, 1);
    const auto two = ParseWith(text, 2);
    ASSERT_TRUE(one.ok() && two.ok()) << one.diagnostics.FormatAll();
    ASSERT_EQ(two.value->frame_count, kMany);
    ASSERT_EQ(two.value->motion.size(), one.value->motion.size());
    EXPECT_EQ(std::memcmp(two.value->motion.data(), one.value->motion.data(), one.value->motion.size() * sizeof(double)), 0)
        << declared;
    EXPECT_EQ(two.diagnostics.FormatAll(), one.diagnostics.FormatAll());
  }
}

// Text the parse is through with is told to text_read (a caller gives its memory back, and it
// reads as garbage here), and asked for again with text_needed before it is read again: for the
// rows after a bad one (which the later share had read) and for a late diagnostic's line. The
// document and the diagnostics are those of an unhooked parse; a file that cannot give the text
// back is an I/O error.
TEST(BvhParallel, TextGivenBackIsAskedForBeforeItIsReadAgain) {
  constexpr int kMany = 160000;  // 11.5 MB: several 4 MiB windows per share
  const std::string clean = Lines(0, kMany);
  const struct {
    const char* what;
    std::string text;
  } cases[] = {
      {"clean", Document(clean)},
      {"fewer rows than declared", Document(clean, kMany + 5)},
      {"bad row late in the first share", Document(Lines(0, kMany / 2 - 10) + "1 2 x\n" + Lines(kMany / 2 - 9, kMany))},
      {"bad row at the end", Document(Lines(0, kMany - 3) + "1 2 3 4 5 6 7 8 9 10\n" + Lines(kMany - 2, kMany))},
      {"leading plus late in the first share", Document(Lines(0, kMany / 2 - 10) + "+1 2 3 4 5 6 7 8 9\n" + Lines(kMany / 2 - 9, kMany), kMany + 1)},
      // 3 MiB of blank lines around the cut: the first share reads through them to its end, the
      // second starts inside them; neither tells text the other may still read.
      {"blank lines across the cut", Document(Lines(0, kMany / 2) + std::string(size_t{3} << 20, '\n') + Lines(kMany / 2, kMany))},
  };
  for (const auto& c : cases) {
    for (int threads : {1, 2}) {
      SCOPED_TRACE(std::string(c.what) + ", " + std::to_string(threads) + " threads");
      const auto plain = ParseWith(c.text, threads);
      std::string text = c.text;
      size_t told = 0, restored = 0;
      std::vector<char> given_back(text.size(), 0);
      std::mutex mutex;  // the hooks are called from every share's thread
      BvhParseOptions options;
      options.threads = threads;
      options.text_read = [&](size_t begin, size_t end) {
        const std::lock_guard<std::mutex> lock(mutex);
        ASSERT_LE(end, text.size());
        std::memset(text.data() + begin, '#', end - begin);
        std::fill(given_back.begin() + static_cast<ptrdiff_t>(begin), given_back.begin() + static_cast<ptrdiff_t>(end), 1);
        told += end - begin;
      };
      options.text_needed = [&](size_t begin, size_t end) {
        const std::lock_guard<std::mutex> lock(mutex);
        end = std::min(end, text.size());
        for (size_t i = begin; i < end; ++i) restored += given_back[i] != 0 ? 1 : 0;
        if (begin < end) std::memcpy(text.data() + begin, c.text.data() + begin, end - begin);
        return true;
      };
      const auto hooked = ParseBvh(text, "t.bvh", options);
      EXPECT_GT(told, size_t{4} << 20);
      // A clean file's text is never asked for again once told.
      if (hooked.diagnostics.empty()) {
        EXPECT_EQ(restored, 0u);
      }
      EXPECT_EQ(hooked.diagnostics.FormatAll(), plain.diagnostics.FormatAll());
      ASSERT_EQ(hooked.ok(), plain.ok());
      if (plain.ok()) {
        ASSERT_EQ(hooked.value->motion.size(), plain.value->motion.size());
        EXPECT_EQ(std::memcmp(hooked.value->motion.data(), plain.value->motion.data(), plain.value->motion.size() * sizeof(double)), 0);
      }
    }
  }
  // The rows after a bad one cannot be had again: an I/O error where they start.
  std::string text = cases[2].text;
  BvhParseOptions options;
  options.threads = 2;
  options.text_read = [&](size_t begin, size_t end) { std::memset(text.data() + begin, '#', end - begin); };
  options.text_needed = [](size_t, size_t) { return false; };
  const auto lost = ParseBvh(text, "t.bvh", options);
  EXPECT_FALSE(lost.ok());
  EXPECT_NE(lost.diagnostics.FormatAll().find("the file changed while it was read"), std::string::npos) << lost.diagnostics.FormatAll();
}

// The canonical conversion notes extreme rotations as its workers convert their ranges of rows:
// the warnings (first frame per joint, in frame order) and the clip are those of one thread.
TEST(BvhParallel, ExtremeRotationWarningsAndTheClipDoNotDependOnThreads) {
  std::string rows = Lines(0, kRows);
  auto put = [&](int row, const std::string& text) {
    size_t at = 0;
    for (int r = 0; r < row; ++r) at = rows.find('\n', at) + 1;
    rows.replace(at, rows.find('\n', at) - at, text);
  };
  put(kRows - 3, "1 2 3 4 5 6 7 8 -3e7");   // Chest, late
  put(kRows / 2 + 5, "1 2 3 9e6 5 6 7 8 9");  // Hips
  put(kRows / 2 + 9, "1 2 3 4 5 6 2e8 8 9");  // Chest, earlier than the first
  put(100, "5e9 2 3 4 5 6 7 8 9");            // a translation: not warned of
  ExpectSameFirstRowOnEveryThreadCount(Document(rows), "huge values");
  const auto first = ParseWith(Document(rows), 2, ClipFrames::kFirst);
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first.value->first_huge_frame[3], kRows / 2 + 5);
  EXPECT_EQ(first.value->first_huge_value[3], 9e6);
  EXPECT_EQ(first.value->first_huge_frame[6], kRows / 2 + 9);
  EXPECT_EQ(first.value->first_huge_frame[8], kRows - 3);
  EXPECT_EQ(first.value->first_huge_frame[0], 100);
  const auto doc = ParseWith(Document(rows), 1);
  ASSERT_TRUE(doc.ok()) << doc.diagnostics.FormatAll();
  const auto one = ToCanonical(*doc.value, "t.bvh", ClipFrames::kAll, 1);
  ASSERT_TRUE(one.ok());
  const std::string report = one.diagnostics.FormatAll();
  EXPECT_NE(report.find("joint 'Hips' frame " + std::to_string(kRows / 2 + 5)), std::string::npos) << report;
  EXPECT_NE(report.find("joint 'Chest' frame " + std::to_string(kRows / 2 + 9)), std::string::npos) << report;
  EXPECT_EQ(report.find("frame 100:"), std::string::npos) << report;
  for (int threads : {2, 3, 4}) {
    const auto many = ToCanonical(*doc.value, "t.bvh", ClipFrames::kAll, threads);
    ASSERT_TRUE(many.ok());
    EXPECT_EQ(many.diagnostics.FormatAll(), report) << threads;
    const Clip& a = one.value->clip;
    const Clip& b = many.value->clip;
    ASSERT_EQ(a.rotations.size(), b.rotations.size());
    EXPECT_EQ(std::memcmp(a.rotations.data(), b.rotations.data(), a.rotations.size() * sizeof(Quat)), 0) << threads;
    ASSERT_EQ(a.translation_track, b.translation_track);
    ASSERT_EQ(a.translation_keys.size(), b.translation_keys.size());
    EXPECT_EQ(std::memcmp(a.translation_keys.data(), b.translation_keys.data(), a.translation_keys.size() * sizeof(Vec3)), 0) << threads;
  }
}

// A real capture: CMU 01_01 (2 MB) on two threads.
TEST(BvhParallel, RealCaptureIsTheOneThreadDocument) {
  const std::string text = test::ReadText(test::SharedData() / "bvh/cmu_cgspeed/01_01.bvh");
  const auto r = ExpectSameOnEveryThreadCount(text, "01_01.bvh");
  ASSERT_TRUE(r.ok());
  EXPECT_GT(r.value->frame_count, 2000);
}

}  // namespace
}  // namespace mocap::formats
