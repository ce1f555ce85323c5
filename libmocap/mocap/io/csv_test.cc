#include "mocap/io/csv.h"

#include <filesystem>
#include <limits>

#include <gtest/gtest.h>

#include "mocap/io/file_util.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

TEST(Csv, WriteReadRoundTripKeepsExactValues) {
  const std::string dir = testing::MakeTempDir("csv");
  const std::string path = JoinPath(dir, "a.csv");
  CsvWriter writer({"name", "value", "count"});
  const double values[] = {0.1, -1e-300, 1.0 / 3.0, 123456789.125, -0.0};
  for (int i = 0; i < 5; ++i) {
    writer.Add(i == 2 ? std::string("with, comma \"q\"") : "row" + std::to_string(i))
        .Add(values[i])
        .Add(static_cast<int64_t>(i) * 10000000000LL);
    writer.EndRow();
  }
  ASSERT_TRUE(writer.Write(path).ok());

  CsvReader reader;
  ASSERT_TRUE(reader.Open(path).ok());
  ASSERT_EQ(reader.header().size(), 3u);
  EXPECT_EQ(reader.Column("count"), 2);
  EXPECT_EQ(reader.Column("nope"), -1);
  for (int i = 0; i < 5; ++i) {
    bool end = true;
    ASSERT_TRUE(reader.Next(&end).ok());
    ASSERT_FALSE(end);
    std::string name;
    double value = 0;
    int64_t count = 0;
    ASSERT_TRUE(reader.GetString(0, &name).ok());
    ASSERT_TRUE(reader.GetDouble(1, &value).ok());
    ASSERT_TRUE(reader.GetInt(2, &count).ok());
    EXPECT_EQ(name, i == 2 ? std::string("with, comma \"q\"") : "row" + std::to_string(i));
    EXPECT_EQ(value, values[i]);  // bit-exact: shortest round-trip formatting
    EXPECT_EQ(count, i * 10000000000LL);
    EXPECT_EQ(reader.line(), i + 2);
  }
  bool end = false;
  ASSERT_TRUE(reader.Next(&end).ok());
  EXPECT_TRUE(end);
}

TEST(Csv, RejectsNonFiniteAndGarbageNamingFileLineAndColumn) {
  for (const char* bad : {"nan", "inf", "-inf", "NaN", "abc", "1.5x", "", "1e999"}) {
    CsvReader reader;
    ASSERT_TRUE(reader.OpenText("t.csv", std::string("a,x\n1,2\n3,") + bad + "\n").ok());
    bool end = false;
    ASSERT_TRUE(reader.Next(&end).ok());
    double value = 0;
    ASSERT_TRUE(reader.GetDouble(1, &value).ok());
    ASSERT_TRUE(reader.Next(&end).ok());
    const Status status = reader.GetDouble(1, &value);
    ASSERT_FALSE(status.ok()) << bad;
    EXPECT_EQ(status.message(), std::string("t.csv:3: column 'x': not a number '") + bad + "'");
  }
}

TEST(Csv, IntegersAreStrict) {
  CsvReader reader;
  ASSERT_TRUE(reader.OpenText("t.csv", "i\n1.5\n99999999999\n 42 \n").ok());
  bool end = false;
  int value = 0;
  ASSERT_TRUE(reader.Next(&end).ok());
  EXPECT_FALSE(reader.GetInt(0, &value).ok());
  ASSERT_TRUE(reader.Next(&end).ok());
  EXPECT_FALSE(reader.GetInt(0, &value).ok());  // does not fit an int
  ASSERT_TRUE(reader.Next(&end).ok());
  ASSERT_TRUE(reader.GetInt(0, &value).ok());
  EXPECT_EQ(value, 42);
}

TEST(Csv, MalformedFilesAreErrors) {
  CsvReader reader;
  EXPECT_NE(reader.Open("/nonexistent/x.csv").message().find("no such file"), std::string::npos);
  EXPECT_NE(reader.OpenText("e.csv", "").message().find("empty file"), std::string::npos);
  EXPECT_NE(reader.OpenText("d.csv", "a,a\n").message().find("duplicate column 'a'"),
            std::string::npos);
  ASSERT_TRUE(reader.OpenText("f.csv", "a,b\r\n\r\n1,2,3\n").ok());  // CRLF and blank lines
  bool end = false;
  const Status status = reader.Next(&end);
  EXPECT_EQ(status.message(), "f.csv:3: expected 2 fields, found 3");
  ASSERT_TRUE(reader.OpenText("q.csv", "a\n\"open\n").ok());
  EXPECT_EQ(reader.Next(&end).message(), "q.csv:2: unterminated quote");
  int column = 0;
  EXPECT_EQ(reader.RequireColumn("z", &column).message(),
            "q.csv: missing column 'z' (the header is 'a')");
}

// Issue 15: spreadsheet programs start a CSV with a UTF-8 byte order mark.
TEST(Csv, AByteOrderMarkIsNotPartOfTheFirstColumn) {
  CsvReader reader;
  ASSERT_TRUE(reader.OpenText("b.csv", "\xEF\xBB\xBFindex,x\n1,2\n").ok());
  EXPECT_EQ(reader.Column("index"), 0);
  bool end = true;
  ASSERT_TRUE(reader.Next(&end).ok());
  EXPECT_EQ(reader.line(), 2);
  int value = 0;
  ASSERT_TRUE(reader.GetInt(0, &value).ok());
  EXPECT_EQ(value, 1);
  // Only at the very start: elsewhere the bytes stay part of the text.
  ASSERT_TRUE(reader.OpenText("c.csv", "a,\xEF\xBB\xBF" "b\n").ok());
  EXPECT_EQ(reader.Column("b"), -1);
}

// Issue 15: messages quote a short, printable excerpt of what the file holds.
TEST(Csv, MessagesQuoteAShortPrintableExcerpt) {
  CsvReader reader;
  const std::string garbage = "x\n" + std::string(5000, 'z') + "\x01\n";
  ASSERT_TRUE(reader.OpenText("g.csv", garbage).ok());
  bool end = false;
  ASSERT_TRUE(reader.Next(&end).ok());
  double value = 0;
  EXPECT_EQ(reader.GetDouble(0, &value).message(),
            "g.csv:2: column 'x': not a number '" + std::string(40, 'z') + "...'");
  ASSERT_TRUE(reader.OpenText("h.csv", "\x89PNG\r\n\x1a\x02\n1\n").ok());
  int column = 0;
  EXPECT_EQ(reader.RequireColumn("index", &column).message(),
            "h.csv: missing column 'index' (the header is '\\x89PNG')");
}

TEST(Csv, FormatDoubleIsShortest) {
  EXPECT_EQ(FormatDouble(0.1), "0.1");
  EXPECT_EQ(FormatDouble(30.0), "30");
  EXPECT_EQ(FormatDouble(std::numeric_limits<double>::quiet_NaN()), "nan");
  double parsed = 0;
  EXPECT_TRUE(ParseDouble(FormatDouble(1e-7), &parsed));
  EXPECT_EQ(parsed, 1e-7);
  EXPECT_TRUE(ParseDouble("+2.5", &parsed));
  EXPECT_EQ(parsed, 2.5);
}

TEST(FileUtil, AtomicWriteReplacesAndLeavesNoTemporary) {
  const std::string dir = testing::MakeTempDir("file_util");
  const std::string path = JoinPath(dir, "f.txt");
  ASSERT_TRUE(WriteFileAtomically(path, "one").ok());
  ASSERT_TRUE(WriteFileAtomically(path, "two").ok());
  std::string contents;
  ASSERT_TRUE(ReadFile(path, &contents).ok());
  EXPECT_EQ(contents, "two");
  int entries = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    (void)entry;
    ++entries;
  }
  EXPECT_EQ(entries, 1);
  EXPECT_FALSE(WriteFileAtomically(JoinPath(dir, "missing/f.txt"), "x").ok());
  EXPECT_TRUE(EnsureDirectory(JoinPath(dir, "a/b/c")).ok());
  EXPECT_FALSE(EnsureDirectory(path).ok());  // a file is in the way
  EXPECT_NE(ReadFile(dir, &contents).message().find("folder"), std::string::npos);
}

}  // namespace
}  // namespace mocap
