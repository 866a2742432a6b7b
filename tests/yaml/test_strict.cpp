// The strict YAML reader every file of the project goes through: what it accepts, and that each
// refusal names the file, the line and the field.
#include "hil/yaml/strict.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

namespace {

using hil::yaml::Document;
using hil::yaml::Map;
using testing::HasSubstr;

std::string error_of(const std::function<void()>& read) {
  try {
    read();
  } catch (const hil::yaml::Error& e) {
    return e.what();
  }
  return "(no error)";
}

constexpr const char* kText = R"(gain: 2.5
count: 7
on: true
name: arm
list: [1, 2, 3]
one: 4
section:
  inner: -1
)";

TEST(StrictYaml, ReadsWhatTheFileSays) {
  const Document doc = Document::parse(kText, "f.yaml");
  Map m = doc.root().map();
  EXPECT_EQ(m["gain"].positive(), 2.5);
  EXPECT_EQ(m["count"].integer(0, 10), 7);
  EXPECT_TRUE(m["on"].boolean());
  EXPECT_EQ(m["name"].choice({"arm", "leg"}), "arm");
  EXPECT_EQ(m["list"].numbers(3), (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(m["one"].number_or_numbers(), std::vector<double>{4});
  Map section = m["section"].map();
  EXPECT_EQ(section["inner"].number(), -1.0);
  EXPECT_FALSE(section["absent"].present());
  section.finish();
  m.finish();
}

TEST(StrictYaml, RefusalsNameFileLineAndField) {
  const Document doc = Document::parse(kText, "f.yaml");
  const auto field = [&](const std::string& key) {
    Map m = doc.root().map();
    return m[key];
  };
  EXPECT_EQ(error_of([&] { (void)field("name").number("kg"); }),
            "f.yaml:4: field 'name': expected a number in kg, got 'arm'");
  EXPECT_EQ(error_of([&] { (void)field("count").integer(0, 5); }),
            "f.yaml:2: field 'count': expected an integer from 0 to 5, got 7");
  EXPECT_EQ(error_of([&] { (void)field("gain").integer(0, 5, "a count"); }),
            "f.yaml:1: field 'gain': expected a count, an integer from 0 to 5, got '2.5'");
  EXPECT_EQ(error_of([&] { (void)field("list").numbers(2); }), "f.yaml:5: field 'list': expected a list of 2 numbers");
  EXPECT_EQ(error_of([&] { (void)field("list").item(1).choice({"a"}); }),
            "f.yaml:5: field 'list[1]': expected one of a (got '2')");
  // A missing field is reported at the line of the mapping that lacks it.
  EXPECT_EQ(error_of([&] {
              Map m = doc.root().map();
              (void)m["section"].map()["gone"].positive("s");
            }),
            "f.yaml:8: field 'section.gone': missing (expected a number > 0 in s)");
  EXPECT_EQ(error_of([&] {
              Map m = doc.root().map();
              (void)m["section"].map()["inner"].non_negative();
            }),
            "f.yaml:8: field 'section.inner': expected a number >= 0, got -1");
  EXPECT_EQ(error_of([&] { (void)field("on").map(); }), "f.yaml:3: field 'on': expected a mapping");
}

TEST(StrictYaml, RefusesUnknownKeysNonFiniteNumbersAndKeysThatAreNotNames) {
  const Document doc = Document::parse("a: 1\nb: .inf\nc: 3\n", "g.yaml");
  Map m = doc.root().map();
  EXPECT_EQ(error_of([&] { m.only({"a", "b"}); }), "g.yaml:3: field 'c': unknown key (expected one of: a, b)");
  (void)m["a"];
  EXPECT_EQ(error_of([&] { (void)m["b"].number(); }), "g.yaml:2: field 'b': expected a finite number, got '.inf'");
  EXPECT_EQ(error_of([&] { m.finish(); }), "g.yaml:3: field 'c': unknown key (expected one of: a, b)");

  const Document odd = Document::parse("[x]: 1\n", "h.yaml");
  EXPECT_EQ(error_of([&] { odd.root().map().only({"x"}); }), "h.yaml:1: field '<top>': keys must be plain names");
}

TEST(StrictYaml, ANodeMadeInMemoryNamesNoLine) {
  Document doc = Document::parse("a: 1\n", "m.yaml");
  doc.tree()["b"] = YAML::Node("x");
  Map m = doc.root().map();
  EXPECT_EQ(error_of([&] { (void)m["b"].number(); }), "m.yaml: field 'b': expected a number, got 'x'");
}

TEST(StrictYaml, FilesThatCannotBeReadSaySo) {
  EXPECT_EQ(error_of([] { (void)Document::load_file("/nonexistent/p.yaml", "parameter file"); }),
            "/nonexistent/p.yaml: cannot open the parameter file");
  const auto path = std::filesystem::temp_directory_path() / "hil-strict-yaml-bad.yaml";
  std::ofstream(path) << "a: 1\nb: [2\n";
  EXPECT_THAT(error_of([&] { (void)Document::load_file(path.string(), "parameter file"); }),
              HasSubstr(path.string() + ":"));
  EXPECT_THAT(error_of([&] { (void)Document::load_file(path.string(), "parameter file"); }), HasSubstr("not valid YAML"));
  std::filesystem::remove(path);
}

TEST(StrictYaml, RethrowsAsTheCallersError) {
  struct CallersError : std::runtime_error {
    using std::runtime_error::runtime_error;
  };
  EXPECT_THROW(hil::yaml::rethrow_as<CallersError>([] {
                 const Document doc = Document::parse("a: x\n", "c.yaml");
                 return doc.root().map()["a"].number();
               }),
               CallersError);
}

}  // namespace
