// Option values and command names through the command line: every bad value is rejected with a
// message naming the option and the value (exit status 2), lists are trimmed and reject empty or
// repeated items, unknown commands are named, and outputs never overwrite inputs.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "cli_harness.hpp"

namespace imfphd {
namespace {

namespace fs = std::filesystem;
using testing::read_text;
using testing::run_cli;
using testing::scratch_dir;
using testing::write_text;

constexpr int kUsageError = 2;

struct BadValue {
  std::string args;
  std::string message;  // expected in stderr
};

TEST(CliOptions, OutOfRangeOrMalformedNumbersNameTheOptionAndTheValue) {
  const auto dir = scratch_dir("options-numbers");
  const std::string out = " --out " + (dir / "o").string();
  const std::vector<BadValue> cases = {
      {"simulate --seed -1" + out, "--seed: '-1' is not an integer in 0..18446744073709551615"},
      {"simulate --seed 18446744073709551616" + out,
       "--seed: '18446744073709551616' is not an integer in 0.."},
      {"simulate --run -1" + out, "--run: '-1' is not an integer in 0.."},
      {"simulate --seed 1.5" + out, "--seed: '1.5' is not an integer"},
      {"simulate --seed 0x10" + out, "--seed: '0x10' is not an integer"},
      {"run --seed -1" + out, "--seed: '-1' is not an integer"},
      {"fit-noise x.csv --seed -1", "--seed: '-1' is not an integer"},
      {"run --runs 99999999999999999999" + out,
       "--runs: '99999999999999999999' is not an integer in 1..100000"},
      {"run --runs 0" + out, "--runs: '0' is not an integer in 1..100000"},
      {"run --runs abc" + out, "--runs: 'abc' is not an integer"},
      {"run --runs 100001" + out, "--runs: '100001' is not an integer in 1..100000"},
      {"run --threads 0" + out, "--threads: '0' is not an integer in 1..1024"},
      {"run --smc-particles 0" + out, "--smc-particles: '0' is not an integer in 1..1000000"},
      {"run --c 0" + out, "--c: '0' is not a number > 0"},
      {"run --c nan" + out, "--c: 'nan' is not a finite number > 0"},
      {"eval --truth t --est e --c inf", "--c: 'inf' is not a finite number > 0"},
      {"eval --truth t --est e --p 0.5", "--p: '0.5' is not a number >= 1"},
      {"eval --truth t --est e --scans 0", "--scans: '0' is not an integer in 1.."},
      {"fit-noise x.csv --components 0", "--components: '0' is not an integer in 1..64"},
      {"fit-noise x.csv --max-components 65", "--max-components: '65' is not an integer in 1..64"},
      {"bench --tiles 0", "--tiles: '0' is not an integer in 1..10000"},
      {"bench --tiles 1,-2", "--tiles: '-2' is not an integer in 1..10000"},
      {"bench --threads 0", "--threads: '0' is not an integer in 1..1024"},
      {"bench --min-time -1", "--min-time: '-1' is not a number >= 0"},
  };
  for (const auto& c : cases) {
    const auto r = run_cli(c.args, dir);
    EXPECT_EQ(r.status, kUsageError) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
    EXPECT_EQ(r.err.find("179769313"), std::string::npos) << c.args << ": DBL_MAX in " << r.err;
    EXPECT_FALSE(fs::exists(dir / "o")) << c.args;
  }
}

TEST(CliOptions, ListsAreTrimmedAndRejectEmptyOrRepeatedItems) {
  const auto dir = scratch_dir("options-lists");
  const std::string out = " --out " + (dir / "o").string();
  const std::vector<BadValue> cases = {
      {"run --runs 1 --filters smc-phd --smc-particles 100,100" + out,
       "--smc-particles: '100' is listed twice"},
      {"run --runs 1 --filters smc-phd --smc-particles 100,0100" + out,
       "--smc-particles: '100' is listed twice"},
      {"run --runs 1 --filters imf-gmphd," + out, "--filters: empty item in the list 'imf-gmphd,'"},
      {"run --runs 1 --filters imf-gmphd,,gmphd-matched" + out, "--filters: empty item"},
      {"run --runs 1 --filters ''" + out, "--filters: the list is empty"},
      {"run --runs 1 --filters imf-gmphd,imf-gmphd" + out, "--filters: 'imf-gmphd' is listed twice"},
      {"bench --tiles 1,1", "--tiles: '1' is listed twice"},
      {"bench --filters imf-gmphd,", "--filters: empty item"},
  };
  for (const auto& c : cases) {
    const auto r = run_cli(c.args, dir);
    EXPECT_EQ(r.status, kUsageError) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir / "o")) << c.args;
  }
  // Spaces around the items are not part of the names.
  const auto r =
      run_cli("bench --tiles ' 1 ' --scans 2 --min-time 0 --filters 'gmphd-matched , imf-gmphd'", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("gmphd-matched"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("imf-gmphd"), std::string::npos) << r.out;
}

// Values each option accepts on its own but that cannot go together, and an output folder that
// is a file, are bad command lines too: status 2, the options named, before any work is done.
TEST(CliOptions, OptionsThatCannotGoTogetherAreBadCommandLines) {
  const auto dir = scratch_dir("options-together");
  ASSERT_EQ(run_cli("simulate --out " + (dir / "sim").string(), dir).status, 0);
  const std::string files = " --truth " + (dir / "sim" / "truth.csv").string() + " --est " +
                            (dir / "sim" / "truth.csv").string() + " --out " + (dir / "m.csv").string();
  write_text(dir / "afile", "mine\n");
  const std::vector<BadValue> cases = {
      {"eval" + files + " --p 300", "--c, --p: metrics: c^p exceeds the largest double"},
      {"eval" + files + " --c 1e-320", "--c, --p: metrics: c^p is below the smallest normal double"},
      {"run --runs 1 --filters imf-gmphd --p 300 --out " + (dir / "r").string(), "--c, --p: metrics: c^p"},
      {"run --runs 1 --filters gmphd-nominal --smc-particles 100 --out " + (dir / "r").string(),
       "--smc-particles: needs smc-phd in --filters"},
      {"simulate --out " + (dir / "afile").string(), "exists and is not a folder"},
      // The other way round: a folder where a file is to be written.
      {"track --meas " + (dir / "sim" / "meas.csv").string() + " --out " + (dir / "sim").string(),
       "--out: '" + (dir / "sim").string() + "' is a folder; a file name is needed here"},
      {"eval --truth " + (dir / "sim" / "truth.csv").string() + " --est " +
           (dir / "sim" / "truth.csv").string() + " --out " + (dir / "sim").string(),
       "--out: '" + (dir / "sim").string() + "' is a folder"},
      {"bench --tiles 1 --out " + (dir / "sim").string(),
       "--out: '" + (dir / "sim").string() + "' is a folder"},
  };
  for (const auto& c : cases) {
    const auto r = run_cli(c.args, dir);
    EXPECT_EQ(r.status, kUsageError) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.args << ": " << r.out;
  }
  EXPECT_FALSE(fs::exists(dir / "m.csv"));
  EXPECT_FALSE(fs::exists(dir / "r"));
  EXPECT_EQ(read_text(dir / "afile"), "mine\n");
}

TEST(CliOptions, UnknownCommandsOptionsAndEmptyPathsAreNamed) {
  const auto dir = scratch_dir("options-commands");
  const std::vector<BadValue> cases = {
      {"frobnicate",
       "unknown command 'frobnicate'; commands: scenario, simulate, track, eval, fit-noise, run, sweep, "
       "bench"},
      {"--bogus", "unknown option '--bogus'"},
      {"", "a command is required; commands: scenario, simulate"},
      {"scenario frobnicate", "unknown command 'frobnicate'; commands: show"},
      {"simulate --out ''", "--out: the path is empty"},
      {"run --out ''", "--out: the path is empty"},
      {"track --meas ''", "--meas: the path is empty"},
  };
  for (const auto& c : cases) {
    const auto r = run_cli(c.args, dir);
    EXPECT_EQ(r.status, kUsageError) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
    EXPECT_EQ(r.err.find("A subcommand is required"), std::string::npos) << c.args << ": " << r.err;
  }
  // `help` is --help, on the program or on a command.
  auto r = run_cli("help", dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("simulate"), std::string::npos) << r.out;
  r = run_cli("help run", dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("--smc-particles"), std::string::npos) << r.out;
  // The positional NAME of scenario show is not --scenario.
  r = run_cli("scenario show nope", dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("scenario show: 'nope' is neither"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("--scenario"), std::string::npos) << r.err;
}

TEST(CliOptions, AnOutputThatIsAnInputIsRejectedAndTheInputKept) {
  const auto dir = scratch_dir("options-same-file");
  ASSERT_EQ(run_cli("simulate --seed 3 --out " + dir.string(), dir).status, 0);
  const std::string meas = read_text(dir / "meas.csv"), truth = read_text(dir / "truth.csv");
  auto r =
      run_cli("track --meas " + (dir / "meas.csv").string() + " --out " + (dir / "meas.csv").string(), dir);
  EXPECT_EQ(r.status, kUsageError);
  EXPECT_NE(r.err.find("--out: '" + (dir / "meas.csv").string() + "' is the same file as --meas"),
            std::string::npos)
      << r.err;
  // Another spelling of the same file.
  r = run_cli("track --meas " + (dir / "meas.csv").string() + " --out " + (dir / "." / "meas.csv").string(),
              dir);
  EXPECT_EQ(r.status, kUsageError) << r.err;
  EXPECT_EQ(read_text(dir / "meas.csv"), meas);

  ASSERT_EQ(run_cli("track --meas " + (dir / "meas.csv").string() + " --out " + (dir / "e.csv").string(), dir)
                .status,
            0);
  for (const std::string input : {"--truth", "--est"}) {
    const fs::path target = input == "--truth" ? dir / "truth.csv" : dir / "e.csv";
    const std::string before = read_text(target);
    r = run_cli("eval --truth " + (dir / "truth.csv").string() + " --est " + (dir / "e.csv").string() +
                    " --out " + target.string(),
                dir);
    EXPECT_EQ(r.status, kUsageError) << input;
    EXPECT_NE(r.err.find("is the same file as " + input), std::string::npos) << r.err;
    EXPECT_EQ(read_text(target), before) << input;
  }
  EXPECT_EQ(read_text(dir / "truth.csv"), truth);
}

}  // namespace
}  // namespace imfphd
