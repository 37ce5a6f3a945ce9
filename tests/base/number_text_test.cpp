// SPDX-License-Identifier: MIT
// ParsePlainDecimal (the motion readers' fast path, four fraction digits at once where there are
// four) against an independent reading of where the number ends and against ParseDecimal
// (fast_float) for its value, bit for bit.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>

#include "mocap/base/number_text.h"

namespace mocap {
namespace {

// Where the plain decimal at `p` ends, read one byte at a time: -?digits[.digits], or nullptr
// where ParsePlainDecimal must decline (no digits, more than 15, an exponent next).
const char* PlainDecimalEnd(const char* p, const char* end, int& digit_count) {
  if (p < end && *p == '-') ++p;
  digit_count = 0;
  auto digit = [&](const char* q) { return q < end && *q >= '0' && *q <= '9'; };
  while (digit(p)) ++p, ++digit_count;
  if (p < end && *p == '.') {
    ++p;
    while (digit(p)) ++p, ++digit_count;
  }
  if (digit_count == 0 || digit_count > 15 || (p < end && (*p == 'e' || *p == 'E'))) return nullptr;
  return p;
}

TEST(NumberText, PlainDecimalAgreesWithTheByteLoopAndFastFloat) {
  std::mt19937 rng(17);
  const std::string fillers = "0123456789:/ .-eE\t\n\xff\x80\xba\x2f\x3a";
  int accepted = 0, declined = 0;
  for (int n = 0; n < 200000; ++n) {
    std::string text;
    if (rng() % 3 == 0) text += '-';
    for (int k = static_cast<int>(rng() % 6); k > 0; --k) text += static_cast<char>('0' + rng() % 10);
    if (rng() % 4 != 0) {
      text += '.';
      for (int k = static_cast<int>(rng() % 19); k > 0; --k) text += static_cast<char>('0' + rng() % 10);
    }
    // Now and then a byte that is not a digit inside or right after the digits, and some tail.
    if (rng() % 3 == 0 && !text.empty()) text[rng() % text.size()] = fillers[rng() % fillers.size()];
    for (int k = static_cast<int>(rng() % 12); k > 0; --k) text += fillers[rng() % fillers.size()];
    const char* begin = text.data();
    const char* end = begin + text.size();
    int digits = 0;
    const char* want = PlainDecimalEnd(begin, end, digits);
    double got = 0;
    const char* at = ParsePlainDecimal(begin, end, got);
    ASSERT_EQ(at, want) << "'" << text << "'";
    if (!at) {
      ++declined;
      continue;
    }
    ++accepted;
    const std::optional<double> exact = ParseDecimal(std::string_view(begin, static_cast<size_t>(at - begin)));
    ASSERT_TRUE(exact.has_value()) << text;
    ASSERT_EQ(std::memcmp(&got, &*exact, sizeof(double)), 0) << "'" << text << "': " << got << " vs " << *exact;
  }
  EXPECT_GT(accepted, 50000);
  EXPECT_GT(declined, 10000);
}

// At the 15-digit limit and around it.
TEST(NumberText, PlainDecimalAtTheDigitLimit) {
  for (const char* text : {"0.1234", "-0.123", "1.12345", "0.0000", "9.9999", "0.1:34", "0.12/4", "0.123\xff",
                           "0.12345678", "0.123456789", "-1.1234567812345", "12345.1234567890", "1234567.12345678",
                           "0.00000000", "9.99999999", "99999999.9999999", "0.123456781234567"}) {
    double got = 0;
    const char* end = text + std::strlen(text);
    const char* at = ParsePlainDecimal(text, end, got);
    int digits = 0;
    ASSERT_EQ(at, PlainDecimalEnd(text, end, digits)) << text;
    if (!at) continue;
    const std::optional<double> exact = ParseDecimal(std::string_view(text, static_cast<size_t>(at - text)));
    ASSERT_TRUE(exact.has_value()) << text;
    EXPECT_EQ(got, *exact) << text;
  }
}

}  // namespace
}  // namespace mocap
