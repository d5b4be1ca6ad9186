#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "imfphd/io/estimates_csv.hpp"
#include "imfphd/io/measurements_csv.hpp"
#include "imfphd/io/truth_csv.hpp"

namespace imfphd {
namespace {
namespace fs = std::filesystem;

const std::string kGmFilters = "gmphd-nominal,gmphd-matched,imf-gmphd,mixture-gmphd";

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// A fresh, empty folder per test.
fs::path fresh_dir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("imfphd_cli_run_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Runs the CLI through the shell; returns its exit status.
int run_cli(const std::string& args, const fs::path& stderr_file, const std::string& env = "") {
  const std::string command = env + (env.empty() ? "" : " ") + "'" + std::string(IMFPHD_CLI_PATH) + "' " +
                              args + " > /dev/null 2> '" + stderr_file.string() + "'";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Reads a CSV of numbers with a header into columns by name.
struct Table {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
  std::vector<double> column(const std::string& name) const {
    std::vector<double> out;
    for (std::size_t c = 0; c < names.size(); ++c)
      if (names[c] == name)
        for (const auto& row : rows) out.push_back(row.at(c));
    return out;
  }
};

Table read_numeric_csv(const fs::path& path) {
  std::ifstream in(path);
  Table t;
  std::string line;
  EXPECT_TRUE(std::getline(in, line)) << path;
  std::stringstream header(line);
  for (std::string name; std::getline(header, name, ',');) t.names.push_back(name);
  while (std::getline(in, line)) {
    std::stringstream fields(line);
    std::vector<double> row;
    for (std::string field; std::getline(fields, field, ',');) {
      char* end = nullptr;
      row.push_back(std::strtod(field.c_str(), &end));
      EXPECT_EQ(*end, '\0') << path << ": not a number: " << field;
    }
    EXPECT_EQ(row.size(), t.names.size()) << path << ": " << line;
    t.rows.push_back(row);
  }
  return t;
}

double mean(const std::vector<double>& v) {
  double sum = 0.0;
  for (const double x : v) sum += x;
  return sum / static_cast<double>(v.size());
}

void expect_png(const fs::path& path) {
  const std::string bytes = read_text(path);
  ASSERT_GE(bytes.size(), 8u) << path;
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << path;
}

void expect_svg(const fs::path& path) {
  const std::string text = read_text(path);
  const auto open = text.find("<svg");
  const auto close = text.rfind("</svg>");
  ASSERT_NE(open, std::string::npos) << path;
  ASSERT_NE(close, std::string::npos) << path;
  EXPECT_LT(open, close) << path;
}

// No temporary left from an atomic write anywhere under dir.
void expect_no_temporaries(const fs::path& dir) {
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
}

TEST(CliRun, WritesEveryOutputFileConsistently) {
  const fs::path dir = fresh_dir("outputs");
  ASSERT_EQ(
      run_cli("run --runs 3 --threads 2 --filters " + kGmFilters + " --out '" + (dir / "out").string() + "'",
              dir / "stderr.txt"),
      0)
      << read_text(dir / "stderr.txt");
  const fs::path out = dir / "out";
  // Quiet on a non-terminal stderr.
  EXPECT_EQ(read_text(dir / "stderr.txt"), "");

  const auto summary = nlohmann::json::parse(read_text(out / "summary.json"));
  EXPECT_EQ(summary.at("runs").get<int>(), 3);
  EXPECT_EQ(summary.at("seed").get<int>(), 1);
  EXPECT_FALSE(summary.at("interrupted").get<bool>());
  const auto info = nlohmann::json::parse(read_text(out / "run_info.json"));
  EXPECT_EQ(info.at("threads").get<int>(), 2);
  EXPECT_TRUE(info.at("figures").get<bool>());

  const auto& filters = summary.at("filters");
  ASSERT_EQ(filters.size(), 4u);
  for (const auto& f : filters) {
    const std::string name = f.at("filter").get<std::string>();
    const Table per_scan = read_numeric_csv(out / name / "per_scan.csv");
    ASSERT_EQ(per_scan.rows.size(), 100u) << name;
    EXPECT_EQ(per_scan.names.size(), 21u);
    // The summary's means are the means of the per-scan means.
    EXPECT_NEAR(mean(per_scan.column("ospa_mean")), f.at("mean_ospa").get<double>(), 1e-12) << name;
    EXPECT_NEAR(mean(per_scan.column("gospa_mean")), f.at("mean_gospa").get<double>(), 1e-12) << name;
    EXPECT_NEAR(mean(per_scan.column("card_error_mean")), f.at("mean_cardinality_error").get<double>(),
                1e-12);
    EXPECT_NEAR(mean(per_scan.column("card_est_mean")), f.at("mean").at("card_est").get<double>(), 1e-12);
    for (const double sd : per_scan.column("ospa_std")) EXPECT_GE(sd, 0.0);
    const EstimateHistory est = read_estimates_csv(out / "first_run" / name / "est.csv", 100);
    EXPECT_EQ(est.scan_count(), 100);
  }
  std::istringstream timing(read_text(out / "timing.csv"));
  std::string line;
  ASSERT_TRUE(std::getline(timing, line));
  EXPECT_EQ(line, "filter,ms_per_scan");
  std::size_t timing_rows = 0;
  for (; std::getline(timing, line); ++timing_rows) {
    const auto comma = line.find(',');
    ASSERT_NE(comma, std::string::npos) << line;
    EXPECT_EQ(line.substr(0, comma), filters[timing_rows].at("filter").get<std::string>());
    EXPECT_GT(std::strtod(line.c_str() + comma + 1, nullptr), 0.0) << line;
  }
  EXPECT_EQ(timing_rows, 4u);

  // fitted_noise.toml holds the summary's components, weights exactly.
  const std::string toml = read_text(out / "fitted_noise.toml");
  const auto& components = summary.at("noise").at("components");
  ASSERT_GE(components.size(), 1u);
  std::size_t tables = 0;
  std::vector<double> weights;
  std::istringstream lines(toml);
  for (std::string toml_line; std::getline(lines, toml_line);) {
    if (toml_line == "[[noise]]") ++tables;
    if (toml_line.rfind("w = ", 0) == 0) weights.push_back(std::strtod(toml_line.c_str() + 4, nullptr));
  }
  EXPECT_EQ(tables, components.size());
  ASSERT_EQ(weights.size(), components.size());
  for (std::size_t l = 0; l < weights.size(); ++l) EXPECT_EQ(weights[l], components[l].at("w").get<double>());

  EXPECT_EQ(read_truth_csv(out / "first_run" / "truth.csv", 100).scan_count(), 100);
  EXPECT_EQ(read_measurements_csv(out / "first_run" / "meas.csv", 100).scan_count(), 100);

  const std::string md = read_text(out / "summary.md");
  for (const auto& f : filters)
    EXPECT_NE(md.find("| " + f.at("filter").get<std::string>() + " |"), std::string::npos);

  for (const char* figure : {"trajectories", "estimates", "ospa", "cardinality"}) {
    EXPECT_TRUE(fs::is_regular_file(out / "figures" / (std::string(figure) + ".gp"))) << figure;
    expect_png(out / "figures" / (std::string(figure) + ".png"));
    expect_svg(out / "figures" / (std::string(figure) + ".svg"));
  }
  expect_no_temporaries(out);
  fs::remove_all(dir);
}

TEST(CliRun, SummaryJsonIsByteIdenticalForOneAndTwoThreads) {
  const fs::path dir = fresh_dir("threads");
  for (const char* threads : {"1", "2"})
    ASSERT_EQ(run_cli(std::string("run --runs 3 --no-figures --seed 5 --filters ") + kGmFilters +
                          " --threads " + threads + " --out '" + (dir / threads).string() + "'",
                      dir / "stderr.txt"),
              0)
        << read_text(dir / "stderr.txt");
  const std::string one = read_text(dir / "1" / "summary.json");
  EXPECT_FALSE(one.empty());
  EXPECT_EQ(one, read_text(dir / "2" / "summary.json"));
  for (const std::string name : {"gmphd-nominal", "imf-gmphd"})
    EXPECT_EQ(read_text(dir / "1" / name / "per_scan.csv"), read_text(dir / "2" / name / "per_scan.csv"));
  fs::remove_all(dir);
}

TEST(CliRun, WithoutGnuplotSkipsFiguresAndSucceeds) {
  const fs::path dir = fresh_dir("nognuplot");
  ASSERT_EQ(run_cli("run --runs 1 --filters gmphd-nominal --out '" + (dir / "out").string() + "'",
                    dir / "stderr.txt", "PATH=/nonexistent"),
            0);
  EXPECT_NE(read_text(dir / "stderr.txt").find("gnuplot"), std::string::npos);
  EXPECT_TRUE(fs::is_regular_file(dir / "out" / "figures" / "ospa.gp"));
  EXPECT_FALSE(fs::exists(dir / "out" / "figures" / "ospa.png"));
  EXPECT_TRUE(fs::is_regular_file(dir / "out" / "summary.json"));
  fs::remove_all(dir);
}

TEST(CliRun, UnknownFilterIsAnError) {
  const fs::path dir = fresh_dir("unknown");
  EXPECT_EQ(run_cli("run --runs 1 --filters gmphd-nominal,nope --out '" + (dir / "out").string() + "'",
                    dir / "stderr.txt"),
            2);  // a bad option value
  EXPECT_NE(read_text(dir / "stderr.txt").find("--filters: unknown filter 'nope'"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "out" / "summary.json"));
  fs::remove_all(dir);
}

// SIGINT at an arbitrary moment: exit status 130, and either nothing was written or a complete
// report of fewer runs than asked, marked interrupted. Both outcomes are valid, so the test does
// not depend on timing.
TEST(CliRun, InterruptStopsCleanlyWithStatus130) {
  const fs::path dir = fresh_dir("interrupt");
  const fs::path out = dir / "out";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, STDOUT_FILENO);
    ::dup2(null, STDERR_FILENO);
    ::execl(IMFPHD_CLI_PATH, IMFPHD_CLI_PATH, "run", "--runs", "100000", "--threads", "2", "--filters",
            "gmphd-nominal", "--no-figures", "--out", out.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  ::kill(pid, SIGINT);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  if (fs::exists(out / "summary.json")) {
    const auto summary = nlohmann::json::parse(read_text(out / "summary.json"));
    EXPECT_TRUE(summary.at("interrupted").get<bool>());
    EXPECT_LT(summary.at("runs").get<int>(), 100000);
    EXPECT_GE(summary.at("runs").get<int>(), 1);
    EXPECT_NE(read_text(out / "summary.md").find("INTERRUPTED"), std::string::npos);
    const Table per_scan = read_numeric_csv(out / "gmphd-nominal" / "per_scan.csv");
    EXPECT_EQ(per_scan.rows.size(), 100u);
  }
  if (fs::exists(out)) expect_no_temporaries(out);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace imfphd
