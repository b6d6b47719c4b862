#include "ibrflow/node.h"

#include <gtest/gtest.h>

using namespace ibrflow;

namespace {
ParamSpec spec_of(NodeTypeBuilder b) { return b.build().params.back(); }
bool mentions(const std::optional<std::string>& e, const std::string& s) {
  return e && e->find(s) != std::string::npos;
}
}  // namespace

TEST(Params, NumbersTypesAndRanges) {
  auto i = spec_of(NodeTypeBuilder("t", 1).param_int("count", 5, 1, 10, "", ""));
  EXPECT_FALSE(check_param(i, 5));
  EXPECT_TRUE(mentions(check_param(i, 11), "'count'"));
  EXPECT_TRUE(mentions(check_param(i, 11), "out of range"));
  EXPECT_TRUE(mentions(check_param(i, 2.5), "integer"));
  EXPECT_TRUE(mentions(check_param(i, "5"), "integer"));
  auto f = spec_of(NodeTypeBuilder("t", 1).param_float("sigma", 1.0, 0.0, std::nullopt, "px", ""));
  EXPECT_FALSE(check_param(f, 3));  // ints are numbers
  EXPECT_TRUE(mentions(check_param(f, -0.1), "out of range"));
  EXPECT_TRUE(mentions(check_param(f, true), "number"));
}

TEST(Params, EnumBoolStringVec) {
  auto e = spec_of(NodeTypeBuilder("t", 1).param_enum("mode", "slic", {"slic", "slico"}, ""));
  EXPECT_FALSE(check_param(e, "slico"));
  EXPECT_TRUE(mentions(check_param(e, "mslic"), "slic, slico"));
  auto b = spec_of(NodeTypeBuilder("t", 1).param_bool("on", true, ""));
  EXPECT_TRUE(mentions(check_param(b, 1), "true or false"));
  auto s = spec_of(NodeTypeBuilder("t", 1).param_path("file", "", ""));
  EXPECT_TRUE(mentions(check_param(s, 3), "string"));
  auto v = spec_of(NodeTypeBuilder("t", 1).param_vec("up", {0, 0, 1}, -1, 1, "", ""));
  EXPECT_FALSE(check_param(v, json::array({0, 1, 0})));
  EXPECT_TRUE(mentions(check_param(v, json::array({0, 1})), "3 numbers"));
  EXPECT_TRUE(mentions(check_param(v, json::array({0, 2, 0})), "out of range"));
}

TEST(Params, CanonicalFormIgnoresSpellingNotValue) {
  auto f = spec_of(NodeTypeBuilder("t", 1).param_float("x", 1.0, std::nullopt, std::nullopt, "", ""));
  EXPECT_EQ(canonical_param(f, 2), canonical_param(f, 2.0));
  EXPECT_EQ(canonical_param(f, 0.1), canonical_param(f, json::parse("0.10000000000000001")));
  EXPECT_NE(canonical_param(f, 0.1), canonical_param(f, 0.1000000001));
}
