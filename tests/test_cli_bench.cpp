#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_harness.hpp"
#include "figures.hpp"
#include "imfphd/core/parallel_for.hpp"

namespace imfphd {
namespace {

TEST(CliBench, WritesOneJsonRowPerTileCountAndFilterWithTheDocumentedKeys) {
  const auto dir = testing::scratch_dir("bench");
  const auto out = dir / "bench.json";
  const auto r = testing::run_cli(
      "bench --tiles 1,4 --scans 3 --filters imf-gmphd,gmphd-matched --no-figure --out " + out.string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto rows = nlohmann::json::parse(testing::read_text(out));
  ASSERT_TRUE(rows.is_array());
  ASSERT_EQ(rows.size(), 4u);
  for (const auto& row : rows) {
    for (const char* key : {"tiles", "targets", "measurements_per_scan", "components", "filter", "threads",
                            "ms_per_scan_median", "ms_per_scan_p90"})
      EXPECT_TRUE(row.contains(key)) << key;
    EXPECT_EQ(row["targets"].get<int>(), 4 * row["tiles"].get<int>())
        << "all targets are alive on timed scans";
    EXPECT_LE(row["ms_per_scan_median"].get<double>(), row["ms_per_scan_p90"].get<double>());
    EXPECT_LE(row["components"].get<double>(), 100.0 * row["tiles"].get<double>()) << "J_max = 100 T";
  }
  EXPECT_NE(r.out.find("ms median"), std::string::npos) << "a table is printed";
}

TEST(CliBench, PhasesAddTheStepTimesToTheTableAndTheJson) {
  const auto dir = testing::scratch_dir("benchphases");
  const char* steps[] = {"ms_predict_median", "ms_update_median", "ms_reduce_median", "ms_extract_median"};
  const auto plain = dir / "plain.json";
  ASSERT_EQ(
      testing::run_cli("bench --tiles 1 --scans 2 --min-time 0 --no-figure --out " + plain.string(), dir)
          .status,
      0);
  for (const char* key : steps)
    EXPECT_FALSE(nlohmann::json::parse(testing::read_text(plain))[0].contains(key)) << key;

  const auto out = dir / "phases.json";
  const auto r = testing::run_cli(
      "bench --tiles 1,4 --scans 2 --min-time 0 --phases --no-figure --out " + out.string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto rows = nlohmann::json::parse(testing::read_text(out));
  ASSERT_EQ(rows.size(), 2u);
  for (const auto& row : rows)
    for (const char* key : steps) {
      ASSERT_TRUE(row.contains(key)) << key;
      EXPECT_GE(row[key].get<double>(), 0.0) << key;
    }
  for (const char* column : {"predict", "update", "reduce", "extract"})
    EXPECT_NE(r.out.find(column), std::string::npos) << column;
}

TEST(CliBench, RejectsAnUnknownFilterAndBadTiles) {
  const auto dir = testing::scratch_dir("benchbad");
  EXPECT_NE(testing::run_cli("bench --tiles 0", dir).status, 0);
  const auto r = testing::run_cli("bench --tiles 1 --filters nosuch", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--filters: unknown filter 'nosuch'"), std::string::npos) << r.err;
}

// The figure's files are named bench.* next to the JSON, so a JSON named like one of them would be
// written twice: rejected, naming --out, before the benchmark runs.
TEST(CliBench, AnOutputNamedLikeAFigureFileIsRejectedBeforeTheBenchmark) {
  const auto dir = testing::scratch_dir("bench-figure-name");
  for (const char* name : {"bench.svg", "bench.dat"}) {
    const auto r =
        testing::run_cli("bench --tiles 1 --scans 2 --min-time 0 --out " + (dir / name).string(), dir);
    EXPECT_EQ(r.status, 2) << name;
    EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--no-figure"), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << "rejected before the benchmark: " << r.out;
  }
  const auto r = testing::run_cli(
      "bench --tiles 1 --scans 2 --min-time 0 --no-figure --out " + (dir / "bench.svg").string(), dir);
  EXPECT_EQ(r.status, 0) << r.err;
}

// "nd/x/." can only name a folder, though none exists yet: rejected, naming --out, before the
// benchmark runs and before any folder is made (it used to pass the check, run, and fail at the end).
TEST(CliBench, AnOutputThatCanOnlyNameAFolderIsRejectedBeforeTheBenchmark) {
  const auto dir = testing::scratch_dir("bench-folder-name");
  for (const std::string tail : {"nd/x/.", "nd/x/..", "nd/x/"}) {
    const auto r = testing::run_cli(
        "bench --tiles 1 --scans 2 --min-time 0 --no-figure --out " + (dir / "nd").string() + tail.substr(2),
        dir);
    EXPECT_EQ(r.status, 2) << tail << ": " << r.err;
    EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << "rejected before the benchmark: " << r.out;
    EXPECT_FALSE(std::filesystem::exists(dir / "nd")) << tail;
  }
}

// A folder where one of the figure's files goes beside the JSON is a bad --out, as a folder given
// as --out itself is.
TEST(CliBench, AFolderInPlaceOfAFigureFileIsABadOut) {
  const auto dir = testing::scratch_dir("bench-figure-folder");
  std::filesystem::create_directories(dir / "bench.svg");
  const auto r =
      testing::run_cli("bench --tiles 1 --scans 2 --min-time 0 --out " + (dir / "r.json").string(), dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("--out: '" + (dir / "bench.svg").string() + "' is a folder"), std::string::npos)
      << r.err;
  EXPECT_TRUE(r.out.empty()) << "rejected before the benchmark: " << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "r.json"));
}

// Without gnuplot the JSON and the figure's data and script are written, and the images of an
// earlier run, which would stand beside data they were not drawn from, are removed.
TEST(CliBench, WithoutGnuplotTheEarlierImagesGoAndTheDataIsWritten) {
  const auto dir = testing::scratch_dir("bench-stale");
  testing::write_text(dir / "bench.png", "old");
  testing::write_text(dir / "bench.svg", "old");
  const auto r = testing::run_cli("bench --tiles 1 --scans 2 --min-time 0 --out " + (dir / "r.json").string(),
                                  dir, {}, "PATH=/nonexistent");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("figure not drawn: gnuplot was not found"), std::string::npos) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(testing::read_text(dir / "r.json")).is_array());
  EXPECT_TRUE(std::filesystem::is_regular_file(dir / "bench.dat"));
  EXPECT_TRUE(std::filesystem::is_regular_file(dir / "bench.gp"));
  EXPECT_FALSE(std::filesystem::exists(dir / "bench.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "bench.svg"));
}

// A temporary folder that cannot be used (TMPDIR naming none) costs the figure, after the work,
// but not the JSON nor the figure's data (it used to end the command with status 1, writing nothing).
TEST(CliBench, AnUnusableTemporaryFolderCostsOnlyTheImages) {
  if (!cli::find_program("gnuplot")) GTEST_SKIP() << "gnuplot is not on PATH: no scratch folder is made";
  const auto dir = testing::scratch_dir("bench-tmpdir");
  const auto r = testing::run_cli("bench --tiles 1 --scans 2 --min-time 0 --out " + (dir / "r.json").string(),
                                  dir, {}, "TMPDIR='" + (dir / "no-such-folder").string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("figure not drawn: no temporary folder"), std::string::npos) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(testing::read_text(dir / "r.json")).is_array());
  EXPECT_TRUE(std::filesystem::is_regular_file(dir / "bench.dat"));
}

// The figure's line runs in order of targets whatever the order of --tiles, so it does not double
// back; the table and the JSON keep the order given.
TEST(CliBench, TheFiguresDataIsInOrderOfTargets) {
  const auto dir = testing::scratch_dir("bench-order");
  const auto r =
      testing::run_cli("bench --tiles 4,1,2 --scans 2 --min-time 0 --out " + (dir / "r.json").string(), dir,
                       {}, "PATH=/nonexistent");
  ASSERT_EQ(r.status, 0) << r.err;
  std::istringstream data(testing::read_text(dir / "bench.dat"));
  std::vector<int> targets;
  for (std::string line; std::getline(data, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    int index = -1, n = 0;
    fields >> index >> n;
    targets.push_back(n);
  }
  EXPECT_EQ(targets, (std::vector<int>{4, 8, 16}));
  const auto rows = nlohmann::json::parse(testing::read_text(dir / "r.json"));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0]["tiles"].get<int>(), 4);
}

// The threads column is the threads the filters used: --threads, at most the CPUs the process may
// run on (it echoed --threads, so --threads 64 on 2 cores read as 64).
TEST(CliBench, TheThreadsColumnIsTheThreadsUsed) {
  const auto dir = testing::scratch_dir("bench-threads");
  const auto r = testing::run_cli(
      "bench --tiles 1 --scans 2 --min-time 0 --threads 64 --no-figure --out " + (dir / "r.json").string(),
      dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto rows = nlohmann::json::parse(testing::read_text(dir / "r.json"));
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0]["threads"].get<std::size_t>(), usable_threads(64));
  if (hardware_threads() > 0) {
    EXPECT_LE(rows[0]["threads"].get<std::size_t>(), hardware_threads());
  }
}

}  // namespace
}  // namespace imfphd
