#include "mocap/io/c3d.h"

#include <cstring>
#include <map>

#include <gtest/gtest.h>

namespace mocap {
namespace {

// Independent readers of the raw bytes, so the checks below hold the file against the user
// guide's layout rather than against our own parser.
int U8(const std::string& b, size_t at) { return static_cast<uint8_t>(b[at]); }
int S8(const std::string& b, size_t at) { return static_cast<int8_t>(b[at]); }
int U16(const std::string& b, size_t at) { return U8(b, at) | (U8(b, at + 1) << 8); }
int S16(const std::string& b, size_t at) { return static_cast<int16_t>(U16(b, at)); }
float F32(const std::string& b, size_t at) {
  uint32_t bits = 0;
  for (int i = 0; i < 4; ++i) bits |= static_cast<uint32_t>(U8(b, at + i)) << (8 * i);
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}
// Word n of the header, 1-based as the guide numbers them.
int HeaderWord(const std::string& b, int n) { return U16(b, 2 * (n - 1)); }
float HeaderFloat(const std::string& b, int n) { return F32(b, 2 * (n - 1)); }

struct RawParameter {
  int type = 0;
  std::vector<int> dims;
  std::string data;
  std::string description;
};

// Walks the parameter section by the guide's record layout: returns GROUP:NAME -> parameter and
// the group names by id; checks every offset lands inside the section and the last one is 0.
void WalkParameters(const std::string& b, std::map<std::string, RawParameter>* parameters,
                    std::map<int, std::string>* groups, size_t* end_of_records) {
  const size_t start = 512 * (U8(b, 0) - 1);
  const size_t end = start + 512 * U8(b, start + 2);
  std::vector<std::pair<int, std::pair<std::string, RawParameter>>> raw;
  size_t at = start + 4;
  while (true) {
    ASSERT_LT(at + 4, end);
    const int n = std::abs(S8(b, at));
    const int id = S8(b, at + 1);
    const std::string name = b.substr(at + 2, n);
    const size_t offset_at = at + 2 + n;
    const int offset = S16(b, offset_at);
    size_t p = offset_at + 2;
    if (id < 0) {
      (*groups)[-id] = name;
      const int m = U8(b, p);
      p += 1 + m;
    } else {
      RawParameter parameter;
      parameter.type = S8(b, p);
      const int d = U8(b, p + 1);
      p += 2;
      int count = 1;
      for (int k = 0; k < d; ++k) {
        parameter.dims.push_back(U8(b, p + k));
        count *= parameter.dims.back();
      }
      p += d;
      parameter.data = b.substr(p, count * std::abs(parameter.type));
      p += parameter.data.size();
      const int m = U8(b, p);
      parameter.description = b.substr(p + 1, m);
      p += 1 + m;
      raw.push_back({id, {name, parameter}});
    }
    // The offset counts from the offset word itself to the next record, so it is exactly the
    // rest of this record.
    if (offset == 0) {
      *end_of_records = p;
      break;
    }
    EXPECT_EQ(offset_at + offset, p) << name;
    at = offset_at + offset;
  }
  for (auto& [id, entry] : raw) {
    ASSERT_TRUE(groups->count(id)) << entry.first;
    (*parameters)[(*groups)[id] + ":" + entry.first] = entry.second;
  }
}

C3dPointData MakePoints(int frames) {
  C3dPointData data;
  data.frame_rate = 30;
  data.first_frame = 5;
  data.labels = {"head", "left_shoulder", "right_ankle"};
  data.descriptions = {"centre of the head", "left shoulder joint", "right ankle joint"};
  data.software = "libmocap mocap-export";
  data.software_version = "0.1.0";
  for (int f = 0; f < frames; ++f) {
    data.positions.push_back({Eigen::Vector3d(10.5 * f, 1700, -3.25),
                              Eigen::Vector3d(180, 1420 + f, 0.125 * f),
                              Eigen::Vector3d(-90, 80, 2400 - f)});
    data.residuals.push_back({0.0, 1.5, f == 1 ? -1.0 : 0.6});
  }
  return data;
}

TEST(C3d, HeaderBlockFollowsTheUserGuideWordByWord) {
  const C3dPointData data = MakePoints(4);
  std::string b;
  ASSERT_TRUE(FormatC3d(data, &b).ok());
  ASSERT_EQ(b.size() % 512, 0u);
  EXPECT_EQ(U8(b, 0), 2);          // word 1, byte 1: the parameter section starts at block 2
  EXPECT_EQ(U8(b, 1), 0x50);       // word 1, byte 2: the C3D key
  EXPECT_EQ(HeaderWord(b, 2), 3);  // points
  EXPECT_EQ(HeaderWord(b, 3), 0);  // analog measurements per frame
  EXPECT_EQ(HeaderWord(b, 4), 5);  // first frame (1-based)
  EXPECT_EQ(HeaderWord(b, 5), 8);  // last frame
  EXPECT_EQ(HeaderWord(b, 6), 0);  // maximum interpolation gap
  // Words 7-8: POINT:SCALE, negative (floating point), the largest coordinate / 32000.
  EXPECT_FLOAT_EQ(HeaderFloat(b, 7), -2400.0f / 32000.0f);
  const int parameter_blocks = U8(b, 512 + 2);
  EXPECT_EQ(HeaderWord(b, 9), 2 + parameter_blocks);  // DATA_START
  EXPECT_EQ(HeaderWord(b, 10), 0);                    // analog samples per frame
  EXPECT_FLOAT_EQ(HeaderFloat(b, 11), 30.0f);         // words 11-12: frame rate
  for (int w = 13; w <= 147; ++w) EXPECT_EQ(HeaderWord(b, w), 0) << "reserved word " << w;
  EXPECT_EQ(HeaderWord(b, 148), 0);      // no label and range section
  EXPECT_EQ(HeaderWord(b, 150), 12345);  // 4-character event labels
  EXPECT_EQ(HeaderWord(b, 151), 0);      // no events
  for (int w = 152; w <= 256; ++w) EXPECT_EQ(HeaderWord(b, w), 0) << "word " << w;
}

TEST(C3d, ParameterSectionFollowsTheUserGuideRecordByRecord) {
  const C3dPointData data = MakePoints(4);
  std::string b;
  ASSERT_TRUE(FormatC3d(data, &b).ok());
  // Parameter header: bytes 3 and 4 are the block count and 83 + processor type (1 = Intel).
  const int blocks = U8(b, 512 + 2);
  EXPECT_GE(blocks, 1);
  EXPECT_EQ(U8(b, 512 + 3), 84);
  // The first record is the POINT group: name length, negative id, name.
  EXPECT_EQ(S8(b, 516), 5);
  EXPECT_LT(S8(b, 517), 0);
  EXPECT_EQ(b.substr(518, 5), "POINT");

  std::map<std::string, RawParameter> p;
  std::map<int, std::string> groups;
  size_t end_of_records = 0;
  WalkParameters(b, &p, &groups, &end_of_records);
  // Unused bytes up to the end of the section are zero.
  for (size_t at = end_of_records; at < 512 + 512u * blocks; ++at) ASSERT_EQ(b[at], 0) << at;

  auto scalar_int = [&](const std::string& key) {
    EXPECT_EQ(p[key].type, 2) << key;
    EXPECT_TRUE(p[key].dims.empty()) << key;
    return S16(p[key].data, 0);
  };
  auto scalar_float = [&](const std::string& key) {
    EXPECT_EQ(p[key].type, 4) << key;
    EXPECT_TRUE(p[key].dims.empty()) << key;
    return F32(p[key].data, 0);
  };
  EXPECT_EQ(scalar_int("POINT:USED"), 3);
  EXPECT_EQ(scalar_float("POINT:SCALE"), HeaderFloat(b, 7));
  EXPECT_EQ(scalar_float("POINT:RATE"), HeaderFloat(b, 11));
  EXPECT_EQ(scalar_int("POINT:DATA_START"), HeaderWord(b, 9));
  EXPECT_EQ(scalar_int("POINT:FRAMES"), HeaderWord(b, 5) - HeaderWord(b, 4) + 1);
  // LABELS: a character array [length, points] in column order, padded with spaces.
  const RawParameter& labels = p["POINT:LABELS"];
  EXPECT_EQ(labels.type, -1);
  ASSERT_EQ(labels.dims, (std::vector<int>{13, 3}));
  EXPECT_EQ(labels.data, "head         left_shoulderright_ankle  ");
  EXPECT_EQ(p["POINT:DESCRIPTIONS"].dims, (std::vector<int>{19, 3}));
  EXPECT_EQ(p["POINT:UNITS"].type, -1);
  EXPECT_EQ(p["POINT:UNITS"].dims, (std::vector<int>{2}));
  EXPECT_EQ(p["POINT:UNITS"].data, "mm");
  EXPECT_EQ(p["POINT:X_SCREEN"].data, "+X");
  EXPECT_EQ(p["POINT:Y_SCREEN"].data, "+Y");
  EXPECT_EQ(scalar_int("ANALOG:USED"), 0);
  EXPECT_EQ(scalar_float("ANALOG:RATE"), 30.0f);
  EXPECT_EQ(p["TRIAL:ACTUAL_START_FIELD"].dims, (std::vector<int>{2}));
  EXPECT_EQ(S16(p["TRIAL:ACTUAL_START_FIELD"].data, 0), 5);
  EXPECT_EQ(S16(p["TRIAL:ACTUAL_END_FIELD"].data, 0), 8);
  EXPECT_EQ(p["MANUFACTURER:COMPANY"].data, "libmocap");
  EXPECT_EQ(p["MANUFACTURER:SOFTWARE"].data, "libmocap mocap-export");
  EXPECT_EQ(p["MANUFACTURER:VERSION_LABEL"].data, "0.1.0");
  for (const auto& [key, parameter] : p) EXPECT_FALSE(parameter.description.empty()) << key;
}

TEST(C3d, PointDataAreFloatsWithResidualWords) {
  const C3dPointData data = MakePoints(3);
  std::string b;
  ASSERT_TRUE(FormatC3d(data, &b).ok());
  const size_t at = 512 * (HeaderWord(b, 9) - 1);
  const float step = -HeaderFloat(b, 7);
  // Frame 2, point 1 (left_shoulder): X Y Z and the residual word as a float.
  const size_t q = at + (2 * 3 + 1) * 16;
  EXPECT_EQ(F32(b, q), 180.0f);
  EXPECT_EQ(F32(b, q + 4), 1422.0f);
  EXPECT_EQ(F32(b, q + 8), 0.25f);
  const int word = static_cast<int>(F32(b, q + 12));
  EXPECT_EQ(word >> 8, 0);                          // no camera mask
  EXPECT_EQ(word & 0xff, std::lround(1.5 / step));  // residual in steps of |POINT:SCALE|
  // Frame 1, point 2 is invalid: residual -1, coordinates 0.
  const size_t invalid = at + (1 * 3 + 2) * 16;
  EXPECT_EQ(F32(b, invalid + 12), -1.0f);
  EXPECT_EQ(F32(b, invalid), 0.0f);
  EXPECT_EQ(b.size(), at + 512u);  // 3 frames x 3 points x 16 bytes, padded to a block
}

TEST(C3d, ReaderGivesBackWhatWasWritten) {
  const C3dPointData data = MakePoints(5);
  std::string b;
  ASSERT_TRUE(FormatC3d(data, &b).ok());
  C3dFile file;
  ASSERT_TRUE(ParseC3d(b, "t.c3d", &file).ok());
  EXPECT_EQ(file.first_frame, 5);
  EXPECT_EQ(file.last_frame, 9);
  EXPECT_EQ(file.Find("point", "labels")->AsStrings(), data.labels);
  EXPECT_EQ(file.Find("POINT", "DESCRIPTIONS")->AsStrings(), data.descriptions);
  EXPECT_EQ(file.Find("POINT", "UNITS")->AsStrings(), (std::vector<std::string>{"mm"}));
  EXPECT_EQ(file.FindGroup("MANUFACTURER")->id, 4);
  ASSERT_EQ(file.positions.size(), 5u);
  const float step = std::abs(file.header_scale);
  for (int f = 0; f < 5; ++f) {
    for (int p = 0; p < 3; ++p) {
      if (data.residuals[f][p] < 0) {
        EXPECT_EQ(file.residuals[f][p], -1.0f);
        continue;
      }
      EXPECT_EQ(file.positions[f][p], data.positions[f][p].cast<float>());
      EXPECT_NEAR(file.residuals[f][p], data.residuals[f][p], step / 2 + 1e-6);
    }
  }
}

TEST(C3d, ReaderReadsIntegerPointData) {
  // Integer format (positive POINT:SCALE): coordinates are int16 x scale; built by hand from a
  // float file by rewriting the scale and the data.
  C3dPointData data = MakePoints(1);
  data.residuals.clear();
  std::string b;
  ASSERT_TRUE(FormatC3d(data, &b).ok());
  C3dFile file;
  ASSERT_TRUE(ParseC3d(b, "t.c3d", &file).ok());
  const C3dParameter* scale = file.Find("POINT", "SCALE");
  ASSERT_NE(scale, nullptr);
  // Find POINT:SCALE's data in the bytes and make it +0.5.
  const std::string needle(reinterpret_cast<const char*>(scale->data.data()), 4);
  const size_t where = b.find(needle, 512);
  ASSERT_NE(where, std::string::npos);
  const float half = 0.5f;
  std::memcpy(&b[where], &half, 4);
  const size_t at = 512 * (HeaderWord(b, 9) - 1);
  const int16_t words[4] = {-20, 3400, 7, 0x0305};  // x, y, z in half-units, mask 3 residual 5
  std::memcpy(&b[at], words, 8);
  ASSERT_TRUE(ParseC3d(b, "t.c3d", &file).ok());
  EXPECT_EQ(file.positions[0][0], Eigen::Vector3f(-10, 1700, 3.5));
  EXPECT_EQ(file.camera_masks[0][0], 3);
  EXPECT_EQ(file.residuals[0][0], 2.5f);
}

TEST(C3d, BadFilesAreErrorsNamingTheProblem) {
  std::string b;
  ASSERT_TRUE(FormatC3d(MakePoints(2), &b).ok());
  C3dFile file;
  EXPECT_EQ(ParseC3d(b.substr(0, 600), "t.c3d", &file).message(),
            "t.c3d: too short for a C3D file (header and parameters)");
  std::string bad = b;
  bad[1] = 0x51;
  EXPECT_EQ(ParseC3d(bad, "t.c3d", &file).message(),
            "t.c3d: not a C3D file (no 0x50 key in the header's second byte)");
  bad = b;
  bad[512 + 3] = 85;  // DEC
  EXPECT_NE(ParseC3d(bad, "t.c3d", &file).message().find("processor type 85"), std::string::npos);
  bad = b;
  bad[512 + 2] = 0;  // no parameter blocks: every record runs off the section
  EXPECT_NE(ParseC3d(bad, "t.c3d", &file).message().find("past the parameter section"),
            std::string::npos);
  EXPECT_NE(ParseC3d(b.substr(0, b.size() - 512), "t.c3d", &file).message().find("past the end"),
            std::string::npos);

  C3dPointData data = MakePoints(2);
  data.positions[1][1].x() = std::nan("");
  EXPECT_FALSE(FormatC3d(data, &b).ok());
  data = MakePoints(2);
  data.labels.push_back("extra");
  EXPECT_FALSE(FormatC3d(data, &b).ok());
  data = MakePoints(2);
  data.frame_rate = 0;
  EXPECT_FALSE(FormatC3d(data, &b).ok());
}

}  // namespace
}  // namespace mocap
