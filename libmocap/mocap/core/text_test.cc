#include "mocap/core/text.h"

#include <string>

#include <gtest/gtest.h>

namespace mocap {
namespace {

TEST(ExcerptTest, ShortPrintableTextIsQuotedAsItIs) {
  EXPECT_EQ(Excerpt("580px"), "'580px'");
  EXPECT_EQ(Excerpt(""), "''");
  EXPECT_EQ(Excerpt("Schultergelenk \xc3\xa4"), "'Schultergelenk \xc3\xa4'");  // UTF-8 kept
}

TEST(ExcerptTest, LongTextIsCut) {
  const std::string long_text(1000, 'a');
  EXPECT_EQ(Excerpt(long_text), "'" + std::string(40, 'a') + "...'");
  EXPECT_EQ(Excerpt("abcdef", 3), "'abc...'");
  EXPECT_EQ(Excerpt("abc", 3), "'abc'");
}

TEST(ExcerptTest, ControlAndBinaryBytesAreEscaped) {
  EXPECT_EQ(Excerpt(std::string("a\nb\rc\td\0e", 9)), "'a\\x0ab\\x0dc\\td\\x00e'");
  EXPECT_EQ(Excerpt("\x89PNG"), "'\\x89PNG'");           // a lone continuation byte
  EXPECT_EQ(Excerpt("\xc3"), "'\\xc3'");                  // a truncated sequence
  EXPECT_EQ(Excerpt("\xed\xa0\x80"), "'\\xed\\xa0\\x80'");  // a UTF-16 surrogate
  EXPECT_EQ(Excerpt("\xc2\x85"), "'\\xc2\\x85'");          // C1 control (NEL)
  EXPECT_EQ(Excerpt("\x7f"), "'\\x7f'");
  // Escapes count as their length: ten binary bytes fill 40 characters.
  EXPECT_EQ(Excerpt(std::string(100, '\xb5')), "'" + std::string() +
                                                   "\\xb5\\xb5\\xb5\\xb5\\xb5\\xb5\\xb5\\xb5\\xb5\\xb5...'");
  EXPECT_EQ(Excerpt("ab\x01", 5), "'ab...'");
}

TEST(ExcerptTest, EveryExcerptIsAPrintableLine) {
  std::string all;
  for (int c = 0; c < 256; ++c) all.push_back(static_cast<char>(c));
  for (size_t start = 0; start < all.size(); ++start) {
    const std::string excerpt = Excerpt(std::string_view(all).substr(start), 300);
    EXPECT_TRUE(IsPrintableLine(excerpt)) << start;
  }
}

TEST(NameOrExcerptTest, PlainNamesStayAsTheyAre) {
  EXPECT_EQ(NameOrExcerpt("left_thigh"), "left_thigh");
  EXPECT_EQ(NameOrExcerpt("cameras[0].fx"), "cameras[0].fx");
  EXPECT_EQ(NameOrExcerpt("two words"), "'two words'");
  EXPECT_EQ(NameOrExcerpt(""), "''");
  EXPECT_EQ(NameOrExcerpt(std::string(50, 'k')), "'" + std::string(40, 'k') + "...'");
  EXPECT_EQ(NameOrExcerpt("\x01"), "'\\x01'");
}

TEST(IsPrintableLineTest, RejectsLineBreaksAndBinary) {
  EXPECT_TRUE(IsPrintableLine("rig.yaml:4: cameras[0].depth.fx: missing key"));
  EXPECT_TRUE(IsPrintableLine("\xc3\xa4"));
  EXPECT_FALSE(IsPrintableLine("two\nlines"));
  EXPECT_FALSE(IsPrintableLine("tab\there"));
  EXPECT_FALSE(IsPrintableLine("\xff"));
  EXPECT_FALSE(IsPrintableLine(std::string("nul\0", 4)));
}

}  // namespace
}  // namespace mocap
