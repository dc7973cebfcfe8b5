// The common TOML reader: every error form "<file>: <key>: <reason>" (and the syntax error's).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>

#include "problem/common/toml_reader.hpp"

namespace tb::test_toml_reader {
namespace {

const char* kText = R"(n = 2.5
i = 3
f = 2.0
b = true
s = "text"
inf_value = inf
nan_value = nan
v3 = [1, 2.5, -inf]
v2 = [1, 2]
v3s = [1, "x", 3]
v3nan = [1, nan, 3]
nums = [1, 2.5]
nums_bad = [1, "x"]
strs = ["a", "b"]
strs_empty = []
strs_bad = ["a", 1]
[t]
a = 1
[t.u]
c = "deep"
)";

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

class Reader : public ::testing::Test {
 protected:
  toml::table tbl = parse_toml(kText, "f.toml");
  TomlReader r{tbl, "f.toml"};
};

TEST(TomlReader, SyntaxErrorNamesFileAndLine) {
  const std::string e = error_of([] { parse_toml("a = 1\nb = [1\n", "f.toml"); });
  EXPECT_EQ(e.rfind("f.toml:2: TOML syntax error: ", 0), 0u) << e;
  EXPECT_EQ(error_of([] { toml_error("f.toml", "k", "why"); }), "f.toml: k: why");
}

TEST_F(Reader, ValuesOfEachType) {
  EXPECT_EQ(r.source(), "f.toml");
  EXPECT_TRUE(r.has("n"));
  EXPECT_FALSE(r.has("absent"));
  EXPECT_EQ(r.number("n"), 2.5);
  EXPECT_EQ(r.number("i"), 3.0);  // an integer is a number
  EXPECT_TRUE(std::isinf(r.number("inf_value")));
  EXPECT_TRUE(std::isnan(r.number("nan_value")));
  EXPECT_EQ(r.finite("i"), 3.0);
  EXPECT_EQ(r.integer("i"), 3);
  EXPECT_TRUE(r.boolean("b"));
  EXPECT_EQ(r.string("s"), "text");
  const std::vector<double> v3 = r.numbers("v3", 3);
  ASSERT_EQ(v3.size(), 3u);
  EXPECT_EQ(v3[1], 2.5);
  EXPECT_TRUE(std::isinf(v3[2]) && v3[2] < 0);  // inf allowed
  EXPECT_EQ(r.numbers("nums"), (std::vector<double>{1.0, 2.5}));
  EXPECT_EQ(r.strings("strs"), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(r.table("t").number("a"), 1.0);
  EXPECT_EQ(r.table("t").table("u").string("c"), "deep");
  EXPECT_EQ(r.as_number(*r.node("nums").as_array()->get(1), "nums"), 2.5);
}

TEST_F(Reader, EachErrorForm) {
  EXPECT_EQ(error_of([&] { r.node("absent"); }), "f.toml: absent: missing");
  EXPECT_EQ(error_of([&] { r.number("absent"); }), "f.toml: absent: missing");
  EXPECT_EQ(error_of([&] { r.number("s"); }), "f.toml: s: must be a number");
  EXPECT_EQ(error_of([&] { r.as_number(r.node("s"), "where"); }), "f.toml: where: must be a number");
  EXPECT_EQ(error_of([&] { r.finite("nan_value"); }), "f.toml: nan_value: must not be nan");
  EXPECT_EQ(error_of([&] { r.finite("inf_value"); }), "f.toml: inf_value: must be finite");
  EXPECT_EQ(error_of([&] { r.integer("f"); }), "f.toml: f: must be an integer");
  EXPECT_EQ(error_of([&] { r.integer("f", "must be a positive integer"); }), "f.toml: f: must be a positive integer");
  EXPECT_EQ(error_of([&] { r.boolean("i"); }), "f.toml: i: must be true or false");
  EXPECT_EQ(error_of([&] { r.string("i"); }), "f.toml: i: must be a string");
  EXPECT_EQ(error_of([&] { r.string("i", "must be a non-empty string"); }), "f.toml: i: must be a non-empty string");
  EXPECT_EQ(error_of([&] { r.numbers("n", 3); }), "f.toml: n: must be an array of 3 numbers");
  EXPECT_EQ(error_of([&] { r.numbers("v2", 3); }), "f.toml: v2: must be an array of 3 numbers");
  EXPECT_EQ(error_of([&] { r.numbers("v3s", 3); }), "f.toml: v3s: must be an array of 3 numbers");
  EXPECT_EQ(error_of([&] { r.numbers("v3nan", 3); }), "f.toml: v3nan: must not contain nan");
  EXPECT_EQ(error_of([&] { r.numbers("n"); }), "f.toml: n: must be an array of numbers");
  EXPECT_EQ(error_of([&] { r.numbers("nums_bad"); }), "f.toml: nums_bad: must be a number");
  EXPECT_EQ(error_of([&] { r.strings("n"); }), "f.toml: n: must be an array of strings");
  EXPECT_EQ(error_of([&] { r.strings("strs_bad"); }), "f.toml: strs_bad: must be an array of strings");
  EXPECT_EQ(error_of([&] { r.strings("strs_empty"); }), "f.toml: strs_empty: must not be empty");
  EXPECT_EQ(error_of([&] { r.table("n"); }), "f.toml: n: must be a table ([n])");
  EXPECT_EQ(error_of([&] { r.table("n", "must be a table with delta"); }), "f.toml: n: must be a table with delta");
  EXPECT_EQ(error_of([&] { r.fail("k", "why"); }), "f.toml: k: why");
}

TEST_F(Reader, SubTablesPrefixTheirKeys) {
  const TomlReader t = r.table("t");
  EXPECT_EQ(error_of([&] { t.number("absent"); }), "f.toml: t.absent: missing");
  EXPECT_EQ(error_of([&] { t.table("a"); }), "f.toml: t.a: must be a table ([t.a])");
  EXPECT_EQ(error_of([&] { t.table("u").number("c"); }), "f.toml: t.u.c: must be a number");
  EXPECT_EQ(error_of([&] { t.fail("a", "why"); }), "f.toml: t.a: why");
  const TomlReader given(*tbl["t"].as_table(), "g.toml", "x.");
  EXPECT_EQ(error_of([&] { given.string("a"); }), "g.toml: x.a: must be a string");
}

TEST_F(Reader, OnlyTheAllowedKeys) {
  const TomlReader t = r.table("t");
  EXPECT_EQ(error_of([&] { t.only({"a", "u"}); }), "");
  // The first unknown key in the table's order; the allowed keys listed sorted.
  EXPECT_EQ(error_of([&] { t.only({"z", "a"}); }), "f.toml: t.u: unknown key (expected one of: a, z)");
  EXPECT_EQ(error_of([&] { t.only({"a"}, "unknown key (known: a)"); }), "f.toml: t.u: unknown key (known: a)");
}

}  // namespace
}  // namespace tb::test_toml_reader
