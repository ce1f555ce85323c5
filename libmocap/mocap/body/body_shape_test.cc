#include "mocap/body/body_shape.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace mocap {
namespace {

bool SameShape(const BodyShape& a, const BodyShape& b) { return a.ToString() == b.ToString(); }

TEST(BodyShape, DefaultsAreValid) {
  const BodyShape shape;
  EXPECT_TRUE(shape.Validate().ok());
  EXPECT_DOUBLE_EQ(shape.height, 1.75);
  EXPECT_EQ(shape.ToString().find("height=1.75,"), 0u);
}

TEST(BodyShape, ParseSetsTheGivenKeysOnTheDefaults) {
  BodyShape shape;
  shape.leg_girth = 1.3;  // Parse starts from the defaults, not from *shape
  ASSERT_TRUE(BodyShape::Parse("height=1.8,hip_width=1.1", &shape).ok());
  EXPECT_DOUBLE_EQ(shape.height, 1.8);
  EXPECT_DOUBLE_EQ(shape.hip_width, 1.1);
  EXPECT_DOUBLE_EQ(shape.leg_girth, 1.0);
  ASSERT_TRUE(BodyShape::Parse(" belly = 1.5 , head_size=0.9,", &shape).ok());
  EXPECT_DOUBLE_EQ(shape.belly, 1.5);
  EXPECT_DOUBLE_EQ(shape.head_size, 0.9);
  ASSERT_TRUE(BodyShape::Parse("", &shape).ok());
  EXPECT_TRUE(SameShape(shape, BodyShape()));
}

TEST(BodyShape, ToStringRoundTripsExactly) {
  std::mt19937 rng(7);
  for (int i = 0; i < 50; ++i) {
    BodyShape shape;
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    shape.height = 1.2 + unit(rng);
    shape.shoulder_width = 0.8 + 0.4 * unit(rng);
    shape.hip_width = 0.8 + 0.4 * unit(rng);
    shape.arm_length = 0.85 + 0.3 * unit(rng);
    shape.leg_length = 0.85 + 0.3 * unit(rng);
    shape.torso_girth = 0.8 + 0.5 * unit(rng);
    shape.belly = 0.5 + 1.4 * unit(rng);
    shape.arm_girth = 0.75 + 0.6 * unit(rng);
    shape.leg_girth = 0.75 + 0.6 * unit(rng);
    shape.head_size = 0.85 + 0.3 * unit(rng);
    ASSERT_TRUE(shape.Validate().ok()) << shape.ToString();
    BodyShape parsed;
    ASSERT_TRUE(BodyShape::Parse(shape.ToString(), &parsed).ok()) << shape.ToString();
    EXPECT_EQ(parsed.height, shape.height);
    EXPECT_EQ(parsed.belly, shape.belly);
    EXPECT_TRUE(SameShape(parsed, shape)) << shape.ToString();
  }
}

TEST(BodyShape, ParseErrorsNameTheKeyAndLeaveTheShape) {
  struct Case {
    const char* text;
    const char* must_mention;
  };
  const Case cases[] = {
      {"height=1.8,wingspan=2", "wingspan"},  // unknown key
      {"height=abc", "height"},               // not a number
      {"height=1.8x", "height"},              // trailing garbage
      {"height=", "height"},                  // empty value
      {"hip_width=nan", "hip_width"},         // not finite
      {"hip_width=inf", "hip_width"},
      {"height=3", "height"},  // out of range
      {"torso_girth=0.1", "torso_girth"},
      {"belly=1.2,belly=1.3", "belly"},  // repeated
      {"height", "height"},              // no '='
      {"height=1.8,,belly=1", "empty"},  // empty item
  };
  for (const Case& c : cases) {
    BodyShape shape;
    shape.arm_girth = 1.2;
    const Status status = BodyShape::Parse(c.text, &shape);
    EXPECT_FALSE(status.ok()) << c.text;
    EXPECT_NE(status.message().find(c.must_mention), std::string::npos)
        << c.text << " -> " << status.message();
    EXPECT_EQ(status.message().find('\n'), std::string::npos);
    EXPECT_DOUBLE_EQ(shape.arm_girth, 1.2) << c.text;
  }
}

TEST(BodyShape, ValidateNamesTheFirstBadField) {
  BodyShape shape;
  shape.leg_length = std::nan("");
  Status status = shape.Validate();
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("leg_length"), std::string::npos);
  shape = BodyShape();
  shape.height = 1.1;
  status = shape.Validate();
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("height"), std::string::npos);
  shape.height = 1.2;  // the range is inclusive
  EXPECT_TRUE(shape.Validate().ok());
}

}  // namespace
}  // namespace mocap
