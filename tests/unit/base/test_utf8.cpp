// The protocol's UTF-8 check against the fuzz oracle's, which reads the Unicode Standard's
// table of well-formed sequences instead of decoding bits: every one- to three-byte string
// and every four-byte lead with a spread of continuations must get the same verdict.
#include <gtest/gtest.h>

#include <string>

#include "base/utf8.h"
#include "fuzz/request_oracle.h"

namespace armctl {
namespace {

TEST(Utf8, AgreesWithTheTableOfWellFormedSequencesUpToThreeBytes) {
  long disagreements = 0;
  std::string s;
  for (unsigned v = 0; v < (1u << 24); ++v) {
    for (const std::size_t n : {std::size_t{1}, std::size_t{2}, std::size_t{3}}) {
      if (n < 3 && (v >> (8 * n)) != 0) continue;
      s.assign(n, '\0');
      for (std::size_t k = 0; k < n; ++k) s[k] = static_cast<char>((v >> (8 * (n - 1 - k))) & 0xFF);
      if (is_utf8(s) != fuzz::oracle::is_utf8(s)) ++disagreements;
    }
  }
  EXPECT_EQ(disagreements, 0);
}

TEST(Utf8, AgreesWithTheTableOfWellFormedSequencesOfFourBytes) {
  const unsigned char tails[] = {0x00, 0x7F, 0x80, 0x8F, 0x90, 0x9F, 0xA0, 0xBF, 0xC0, 0xFF};
  long disagreements = 0, accepted = 0;
  for (unsigned lead = 0xF0; lead <= 0xFF; ++lead) {
    for (unsigned second = 0; second <= 0xFF; ++second) {
      for (const unsigned char third : tails) {
        for (const unsigned char fourth : tails) {
          const std::string s{static_cast<char>(lead), static_cast<char>(second),
                              static_cast<char>(third), static_cast<char>(fourth)};
          accepted += is_utf8(s) ? 1 : 0;
          if (is_utf8(s) != fuzz::oracle::is_utf8(s)) ++disagreements;
        }
      }
    }
  }
  EXPECT_EQ(disagreements, 0);
  EXPECT_GT(accepted, 0);
}

TEST(Utf8, LengthOfEachCharacterAndRefusals) {
  const std::string s = "a\xC3\xA9\xE2\x82\xAC\xF0\x9F\x98\x80";  // a, e-acute, euro, emoji
  EXPECT_EQ(utf8_length(s, 0), 1u);
  EXPECT_EQ(utf8_length(s, 1), 2u);
  EXPECT_EQ(utf8_length(s, 3), 3u);
  EXPECT_EQ(utf8_length(s, 6), 4u);
  EXPECT_EQ(utf8_length(s, 2), 0u);  // a continuation byte alone
  EXPECT_TRUE(is_utf8(s));
  EXPECT_FALSE(is_utf8("\xC0\xAF"));          // overlong '/'
  EXPECT_FALSE(is_utf8("\xED\xA0\x80"));      // a surrogate
  EXPECT_FALSE(is_utf8("\xF4\x90\x80\x80"));  // beyond U+10FFFF
  EXPECT_FALSE(is_utf8("\xE2\x82"));          // truncated
}

}  // namespace
}  // namespace armctl
