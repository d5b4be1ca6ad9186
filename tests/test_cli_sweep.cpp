#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "cli_harness.hpp"
#include "imfphd/io/scenario_toml.hpp"

namespace imfphd {
namespace {
namespace fs = std::filesystem;
using testing::read_text;
using testing::run_cli;
using testing::scratch_dir;
using testing::write_text;

const std::string kFilters = "gmphd-nominal,imf-gmphd,mixture-gmphd";

// The paper's scenario cut to 12 scans with the oracle mixture: a run takes milliseconds.
Scenario short_scenario() {
  Scenario s = paper_scenario();
  s.scans = 12;
  for (auto& t : s.targets) t.dies = std::min(t.dies, s.scans);
  std::erase_if(s.targets, [&](const TargetSpec& t) { return t.born > s.scans; });
  s.noise_fit.oracle = true;
  return s;
}

fs::path write_scenario(const fs::path& dir, const std::string& name, const Scenario& s) {
  const fs::path path = dir / name;
  write_text(path, scenario_to_toml(s));
  return path;
}

std::string quoted(const fs::path& path) {
  return "'" + path.string() + "'";
}

void expect_png(const fs::path& path) {
  const std::string bytes = read_text(path);
  ASSERT_GE(bytes.size(), 8u) << path;
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << path;
}

// The rows of sweep.csv split at commas, header first.
std::vector<std::vector<std::string>> csv_rows(const fs::path& path) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream lines(read_text(path));
  for (std::string line; std::getline(lines, line);) {
    std::vector<std::string> fields;
    std::stringstream parts(line);
    for (std::string field; std::getline(parts, field, ',');) fields.push_back(field);
    rows.push_back(fields);
  }
  return rows;
}

TEST(CliSweep, PointMatchesRunOnTheScenarioEditedByHand) {
  const fs::path dir = scratch_dir("sweep-matches-run");
  const fs::path base = write_scenario(dir, "base.toml", short_scenario());
  Scenario hand = short_scenario();
  hand.model.clutter.rate = 20.0;
  const fs::path edited = write_scenario(dir, "edited.toml", hand);
  const auto sweep = run_cli("sweep --scenario " + quoted(base) +
                                 " --vary clutter.rate=5,20 --runs 2 --seed 3 "
                                 "--threads 1 --filters " +
                                 kFilters + " --out " + quoted(dir / "sweep"),
                             dir);
  ASSERT_EQ(sweep.status, 0) << sweep.err;
  EXPECT_EQ(sweep.err, "");  // quiet on a non-terminal stderr
  EXPECT_NE(sweep.out.find("clutter.rate"), std::string::npos) << sweep.out;
  EXPECT_NE(sweep.out.find("2 points x 2 runs"), std::string::npos) << sweep.out;
  const auto run = run_cli("run --scenario " + quoted(edited) +
                               " --runs 2 --seed 3 --threads 1 --no-figures "
                               "--filters " +
                               kFilters + " --out " + quoted(dir / "run"),
                           dir);
  ASSERT_EQ(run.status, 0) << run.err;

  const fs::path point = dir / "sweep" / "points" / "clutter.rate=20";
  for (const std::string name : {"gmphd-nominal", "imf-gmphd", "mixture-gmphd"})
    EXPECT_EQ(read_text(point / name / "per_scan.csv"), read_text(dir / "run" / name / "per_scan.csv"))
        << name;
  const auto run_summary = nlohmann::json::parse(read_text(dir / "run" / "summary.json"));
  EXPECT_EQ(nlohmann::json::parse(read_text(point / "summary.json")).at("filters"),
            run_summary.at("filters"));

  const auto summary = nlohmann::json::parse(read_text(dir / "sweep" / "summary.json"));
  EXPECT_FALSE(summary.at("interrupted").get<bool>());
  ASSERT_EQ(summary.at("points").size(), 2u);
  const auto& filters = summary.at("points")[1].at("filters");
  const auto rows = csv_rows(dir / "sweep" / "sweep.csv");
  ASSERT_EQ(rows.size(), 7u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"clutter.rate", "filter", "ospa", "gospa", "cardinality_error",
                                               "ms_per_scan"}));
  for (std::size_t f = 0; f < 3; ++f) {
    const auto& expected = run_summary.at("filters")[f];
    for (const char* metric : {"mean_ospa", "mean_gospa", "mean_cardinality_error"})
      EXPECT_EQ(filters[f].at(metric).get<double>(), expected.at(metric).get<double>()) << metric;
    const auto& row = rows[4 + f];
    EXPECT_EQ(row[0], "20");
    EXPECT_EQ(row[1], expected.at("filter").get<std::string>());
    EXPECT_EQ(std::strtod(row[2].c_str(), nullptr), expected.at("mean_ospa").get<double>());
    EXPECT_EQ(std::strtod(row[3].c_str(), nullptr), expected.at("mean_gospa").get<double>());
    EXPECT_EQ(std::strtod(row[4].c_str(), nullptr), expected.at("mean_cardinality_error").get<double>());
  }
  for (const char* figure : {"ospa", "gospa", "cardinality_error", "ms_per_scan"}) {
    EXPECT_TRUE(fs::is_regular_file(dir / "sweep" / "figures" / (std::string(figure) + ".gp"))) << figure;
    expect_png(dir / "sweep" / "figures" / (std::string(figure) + ".png"));
  }
  fs::remove_all(dir);
}

TEST(CliSweep, TwoKeySummaryJsonIsByteIdenticalForOneAndTwoThreads) {
  const fs::path dir = scratch_dir("sweep-threads");
  const fs::path base = write_scenario(dir, "base.toml", short_scenario());
  const std::string args =
      "sweep --scenario " + quoted(base) +
      " --vary clutter.rate=5,20 --vary measurement.p_D=0.8,0.95 --runs 2 --seed 4 --filters " + kFilters;
  const auto one = run_cli(args + " --threads 1 --out " + quoted(dir / "1"), dir);
  ASSERT_EQ(one.status, 0) << one.err;
  const auto two = run_cli(args + " --threads 2 --no-figures --out " + quoted(dir / "2"), dir);
  ASSERT_EQ(two.status, 0) << two.err;
  const std::string summary = read_text(dir / "1" / "summary.json");
  EXPECT_EQ(nlohmann::json::parse(summary).at("points").size(), 4u);
  EXPECT_EQ(summary, read_text(dir / "2" / "summary.json"));
  // The maps: the best filter, and the others relative to mixture-gmphd (which has none of its own).
  for (const char* figure : {"best", "relative_gmphd-nominal", "relative_imf-gmphd"})
    expect_png(dir / "1" / "figures" / (std::string(figure) + ".png"));
  EXPECT_FALSE(fs::exists(dir / "1" / "figures" / "relative_mixture-gmphd.gp"));
  EXPECT_TRUE(fs::is_regular_file(dir / "2" / "figures" / "best.gp"));
  EXPECT_TRUE(
      fs::is_regular_file(dir / "1" / "points" / "clutter.rate=20,measurement.p_D=0.8" / "summary.json"));
  fs::remove_all(dir);
}

TEST(CliSweep, BadKeysAndValuesAreUsageErrorsBeforeAnyRun) {
  const fs::path dir = scratch_dir("sweep-bad-vary");
  const fs::path base = write_scenario(dir, "base.toml", short_scenario());
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--vary clutter.rat=1", "--vary: unknown key 'clutter.rat' (clutter has: rate, region)"},
      {"--vary clutter.rate=5,-1", "--vary: clutter.rate=-1: clutter.rate must be >= 0"},
      {"--vary measurement.p_D=1.5", "--vary: measurement.p_D=1.5: measurement.p_D must be a probability"},
      {"--vary scans=12.5", "--vary: scans=12.5: scans is an integer"},
      {"--vary clutter.rate=5,x", "--vary: clutter.rate=5,x: 'x' is not a finite number"},
      {"--vary clutter.rate=1 --vary clutter.rate=2", "--vary: 'clutter.rate' is varied twice"},
      {"--vary clutter.rate=1 --vary 'measurement.p_D=0.9,1.5'", "measurement.p_D=1.5"},
  };
  for (const auto& [vary, expected] : cases) {
    const auto r = run_cli("sweep --scenario " + quoted(base) + " " + vary +
                               " --runs 1 --filters gmphd-nominal --out " + quoted(dir / "out"),
                           dir);
    EXPECT_EQ(r.status, 2) << vary << ": " << r.err;  // a bad option value
    EXPECT_NE(r.err.find(expected), std::string::npos) << vary << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir / "out")) << vary;
  }
  fs::remove_all(dir);
}

TEST(CliSweep, NoiseWeightNoteIsReportedAndAnEarlierSweepsPointsAreReplaced) {
  const fs::path dir = scratch_dir("sweep-note");
  const fs::path base = write_scenario(dir, "base.toml", short_scenario());
  const std::string common = "sweep --scenario " + quoted(base) +
                             " --runs 1 --filters gmphd-nominal --no-figures --out " + quoted(dir / "out");
  const auto first = run_cli(common + " --vary 'noise[2].w=0.5'", dir);
  ASSERT_EQ(first.status, 0) << first.err;
  const std::string note =
      "noise[2].w=0.5: the other noise weights are scaled by 0.714286 to keep the sum 1 "
      "(noise[1].w = 0.5)";
  EXPECT_NE(first.err.find("imfphd: note: " + note), std::string::npos) << first.err;
  EXPECT_NE(read_text(dir / "out" / "summary.md").find(note), std::string::npos);
  const fs::path point = dir / "out" / "points" / "noise2.w=0.5";
  EXPECT_NE(read_text(point / "fitted_noise.toml").find("w = 0.5\n"), std::string::npos);

  write_text(dir / "out" / "points" / "mine.txt", "a user's file");
  const auto second = run_cli(common + " --vary clutter.rate=5", dir);
  ASSERT_EQ(second.status, 0) << second.err;
  EXPECT_FALSE(fs::exists(point));
  EXPECT_TRUE(fs::is_regular_file(dir / "out" / "points" / "clutter.rate=5" / "summary.json"));
  EXPECT_TRUE(fs::is_regular_file(dir / "out" / "points" / "mine.txt"));
  fs::remove_all(dir);
}

// The sweep runs with stderr on a terminal, so its progress line tells when the first point is done
// (runs 3/9); SIGINT then lands in the second point, whose runs (30000 clutter points a scan) take
// about a third of a second each.
TEST(CliSweep, InterruptKeepsTheFinishedPointsWithStatus130) {
  const fs::path dir = scratch_dir("sweep-interrupt");
  const fs::path base = write_scenario(dir, "base.toml", short_scenario());
  const fs::path out = dir / "out";
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(::grantpt(master), 0);
  ASSERT_EQ(::unlockpt(master), 0);
  const std::string terminal = ::ptsname(master);
  const std::string cli = testing::cli_path();
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    const int tty = ::open(terminal.c_str(), O_RDWR | O_NOCTTY);
    ::dup2(null, STDOUT_FILENO);
    ::dup2(tty, STDERR_FILENO);
    ::execl(cli.c_str(), cli.c_str(), "sweep", "--scenario", base.c_str(), "--vary",
            "clutter.rate=0,30000,30001", "--runs", "3", "--threads", "1", "--filters", "gmphd-nominal",
            "--no-figures", "--out", out.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  std::string shown;
  bool sent = false;
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  for (;;) {
    pollfd fd{master, POLLIN, 0};
    if (::poll(&fd, 1, 50) > 0) {
      char buffer[512];
      const ssize_t n = ::read(master, buffer, sizeof buffer);
      if (n > 0) shown.append(buffer, static_cast<std::size_t>(n));
    }
    if (!sent) {
      const std::regex runs("runs ([0-9]+)/");
      for (auto it = std::sregex_iterator(shown.begin(), shown.end(), runs); it != std::sregex_iterator();
           ++it)
        if (std::stoul((*it)[1].str()) >= 3) sent = true;
      if (sent) ::kill(pid, SIGINT);
    }
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      ADD_FAILURE() << "the sweep did not end; it showed: " << shown;
      break;
    }
  }
  ::close(master);
  ASSERT_TRUE(sent) << shown;
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130) << shown;
  const auto summary = nlohmann::json::parse(read_text(out / "summary.json"));
  EXPECT_TRUE(summary.at("interrupted").get<bool>());
  EXPECT_EQ(summary.at("points_requested").get<int>(), 3);
  const std::size_t completed = summary.at("points").size();
  EXPECT_GE(completed, 1u);
  EXPECT_LT(completed, 3u);
  EXPECT_EQ(summary.at("points")[0].at("values").at("clutter.rate").get<double>(), 0.0);
  EXPECT_TRUE(fs::is_regular_file(out / "points" / "clutter.rate=0" / "gmphd-nominal" / "per_scan.csv"));
  EXPECT_FALSE(fs::exists(out / "points" / "clutter.rate=30001"));
  EXPECT_NE(read_text(out / "summary.md").find("INTERRUPTED"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace imfphd
