// Tests for common/text_proto.h: parse errors that name file:line:column, field locations
// for checks made after parsing, and the "FILE:LINE: PATH: REASON" failure format.
#include "common/text_proto.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "idl/scenario.pb.h"

namespace swarm {
namespace {

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

std::string ParseError(const std::string& text) {
  Scenario s;
  try {
    TextProtoFile::Parse("f.pbtxt", text, &s);
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no ConfigError for:\n" << text;
  return "";
}

TEST(TextProtoFileTest, SyntaxErrorNamesFileLineAndColumn) {
  // Line 2, "agents { count: }": the value is missing; the parser stops at '}', the 17th
  // character of the line.
  const std::string what = ParseError("arena_size: 10\nagents { count: }\n");
  EXPECT_PRED2(Contains, what, "f.pbtxt:2:17:");
  // A wrong value type: line 3, "arena_size: big" -> the identifier starts in column 13.
  EXPECT_PRED2(Contains, ParseError("name: \"x\"\n\narena_size: big\n"), "f.pbtxt:3:13:");
  // An unclosed message runs into the end of the file (line 2).
  EXPECT_PRED2(Contains, ParseError("agents {\n  count: 3\n"), "f.pbtxt:");
}

TEST(TextProtoFileTest, UnknownFieldIsAnErrorNamingTheField) {
  // Line 2 of the file, inside no message; protobuf points just after the name.
  const std::string top = ParseError("arena_size: 10\n  bogus_field: 3\n");
  EXPECT_PRED2(Contains, top, "f.pbtxt:2:");
  EXPECT_PRED2(Contains, top, "bogus_field");
  // A misspelt nested field on line 3.
  const std::string nested = ParseError("arena_size: 10\nagents {\n  radiuss: 0.5\n}\n");
  EXPECT_PRED2(Contains, nested, "f.pbtxt:3:");
  EXPECT_PRED2(Contains, nested, "radiuss");
  // The column is a number >= 1: "f.pbtxt:3:<column>: ...".
  const size_t at = nested.find("f.pbtxt:3:");
  ASSERT_NE(at, std::string::npos);
  EXPECT_GE(std::stoi(nested.substr(at + 10)), 1);
}

constexpr const char* kNested = R"(arena_size: 20
obstacles {
  center { x: 1 y: 1 z: 1 }
  size { x: 1 y: 1 z: 1 }
}
obstacles {
  center { x: 5 y: 5 z: 5 }
  size {
    x: 2
    y: 3
  }
}
agents { count: 3 }
)";

TEST(TextProtoFileTest, LineOfFindsNestedAndRepeatedFields) {
  Scenario s;
  const TextProtoFile file = TextProtoFile::Parse("f.pbtxt", kNested, &s);
  EXPECT_EQ(file.name(), "f.pbtxt");
  EXPECT_EQ(s.obstacles_size(), 2);
  EXPECT_EQ(file.LineOf("arena_size"), 1);
  EXPECT_EQ(file.LineOf("obstacles[0]"), 2);
  EXPECT_EQ(file.LineOf("obstacles[0].size.x"), 4);
  EXPECT_EQ(file.LineOf("obstacles[1]"), 6);
  EXPECT_EQ(file.LineOf("obstacles[1].center.y"), 7);
  EXPECT_EQ(file.LineOf("obstacles[1].size"), 8);
  EXPECT_EQ(file.LineOf("obstacles[1].size.x"), 9);
  EXPECT_EQ(file.LineOf("obstacles[1].size.y"), 10);
  // Left at its default: the nearest written ancestor.
  EXPECT_EQ(file.LineOf("obstacles[1].size.z"), 8);
  EXPECT_EQ(file.LineOf("obstacles[1].motion.speed"), 6);
  EXPECT_EQ(file.LineOf("agents.count"), 13);
  EXPECT_EQ(file.LineOf("agents.radius"), 13);
  // Nothing written on the way: 0. Unknown names and missing elements stop the walk.
  EXPECT_EQ(file.LineOf("sensing.comm_radius"), 0);
  EXPECT_EQ(file.LineOf("no_such_field"), 0);
  EXPECT_EQ(file.LineOf("obstacles[5].size"), 0);
}

TEST(TextProtoFileTest, FailFormatsFileLinePathReason) {
  Scenario s;
  const TextProtoFile file = TextProtoFile::Parse("dir/f.pbtxt", kNested, &s);
  try {
    file.Fail("obstacles[1].size.y", "must be > 0 (got 3)");
    FAIL() << "Fail() returned";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "dir/f.pbtxt:10: obstacles[1].size.y: must be > 0 (got 3)");
  }
}

TEST(TextProtoFileTest, LoadReadsFilesAndNamesMissingOnes) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("text_proto_test_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "ok.pbtxt").string();
  std::ofstream(path) << kNested;
  Scenario s;
  const TextProtoFile file = TextProtoFile::Load(path, &s);
  EXPECT_EQ(file.name(), path);
  EXPECT_FLOAT_EQ(s.arena_size(), 20.0f);
  EXPECT_FLOAT_EQ(s.obstacles(1).size().y(), 3.0f);
  EXPECT_EQ(file.LineOf("obstacles[1].size.x"), 9);

  const std::string missing = (dir / "missing.pbtxt").string();
  try {
    TextProtoFile::Load(missing, &s);
    ADD_FAILURE() << "no ConfigError for a missing file";
  } catch (const ConfigError& e) {
    EXPECT_PRED2(Contains, std::string(e.what()), missing);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace swarm
