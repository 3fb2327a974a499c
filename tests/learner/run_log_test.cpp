#include "learner/run_log.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace swarm {
namespace {

std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void AddRows(RunLog* log, int from, int count) {
  for (int i = from; i < from + count; ++i) {
    MetricsRow row;
    row.steps = 100 * i, row.updates = i, row.mcr = i;
    log->AddRow(row);
  }
  log->Write(RunStatus(), /*all=*/true);
}

// An empty folder of the temporary directory's, named for `name` and this process.
std::filesystem::path FreshDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / (name + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

// The rows: lines after the header, each with every column.
std::vector<std::string> Rows(const std::string& csv) {
  std::vector<std::string> rows;
  std::istringstream in(csv);
  std::string line, header;
  std::getline(in, header);
  const auto columns = std::count(header.begin(), header.end(), ',');
  while (std::getline(in, line)) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), columns) << line;
    rows.push_back(line);
  }
  return rows;
}

TEST(RunLog, MetricsAreAppendedAndAResumeDropsAPartialLastRow) {
  const auto dir = FreshDir("run_log_");
  const auto csv = dir / "metrics.csv";
  {
    RunLog log(dir.string(), TrainConfig(), Scenario(), /*resume=*/false);
    AddRows(&log, 1, 3);
    AddRows(&log, 4, 2);  // appended, not rewritten
  }
  ASSERT_EQ(Rows(Slurp(csv)).size(), 5u);
  EXPECT_EQ(Rows(Slurp(csv)).back().rfind("500,5,", 0), 0u) << Slurp(csv);
  // A crash in the middle of a row: the resumed run goes on after the last whole one.
  std::ofstream(csv, std::ios::app) << "600,6,0.5";
  {
    RunLog log(dir.string(), TrainConfig(), Scenario(), /*resume=*/true);
    AddRows(&log, 6, 1);
  }
  const std::vector<std::string> rows = Rows(Slurp(csv));
  ASSERT_EQ(rows.size(), 6u) << Slurp(csv);
  EXPECT_EQ(rows[4].rfind("500,5,", 0), 0u);
  EXPECT_EQ(rows[5].rfind("600,6,", 0), 0u);
  // A new run in the same folder starts the file again.
  {
    RunLog log(dir.string(), TrainConfig(), Scenario(), /*resume=*/false);
    AddRows(&log, 1, 1);
  }
  EXPECT_EQ(Rows(Slurp(csv)).size(), 1u);
  std::filesystem::remove_all(dir);
}

// A resume looks only at the file's end for the last whole row: a long run's file is large.
TEST(RunLog, AResumeOfALargeFileKeepsEveryWholeRow) {
  const auto dir = FreshDir("run_log_large_");
  const auto csv = dir / "metrics.csv";
  {
    RunLog log(dir.string(), TrainConfig(), Scenario(), /*resume=*/false);
    AddRows(&log, 1, 5000);
  }
  ASSERT_GT(std::filesystem::file_size(csv), 128u << 10);  // past the 64 KiB looked at
  std::ofstream(csv, std::ios::app) << "500100,5001,0.5";
  {
    RunLog log(dir.string(), TrainConfig(), Scenario(), /*resume=*/true);
    AddRows(&log, 5001, 1);
  }
  std::vector<std::string> rows = Rows(Slurp(csv));
  ASSERT_EQ(rows.size(), 5001u);
  EXPECT_EQ(rows[4999].rfind("500000,5000,", 0), 0u);
  EXPECT_EQ(rows[5000].rfind("500100,5001,", 0), 0u);
  // A file whose end holds no row end at all (not ours) starts again rather than being cut.
  std::ofstream(csv, std::ios::trunc) << std::string(70 << 10, 'x');
  {
    RunLog log(dir.string(), TrainConfig(), Scenario(), /*resume=*/true);
    AddRows(&log, 1, 1);
  }
  rows = Rows(Slurp(csv));
  ASSERT_EQ(rows.size(), 1u) << Slurp(csv).substr(0, 200);
  EXPECT_EQ(rows[0].rfind("100,1,", 0), 0u);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace swarm
