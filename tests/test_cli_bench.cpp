#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_harness.hpp"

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

}  // namespace
}  // namespace imfphd
