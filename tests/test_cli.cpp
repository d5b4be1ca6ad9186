#include <gtest/gtest.h>

#include <algorithm>

#include "cli_harness.hpp"
#include "imfphd/filters/filter_kind.hpp"
#include "imfphd/io/estimates_csv.hpp"
#include "imfphd/io/measurements_csv.hpp"
#include "imfphd/io/scenario_toml.hpp"
#include "imfphd/io/truth_csv.hpp"
#include "imfphd/sim/simulate.hpp"

namespace imfphd {
namespace {

using testing::read_text;
using testing::run_cli;
using testing::scratch_dir;
using testing::write_text;

TEST(Cli, ScenarioShowPaperPrintsTheShippedFile) {
  const auto dir = scratch_dir("show");
  const auto r = run_cli("scenario show paper", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, read_text(std::filesystem::path(IMFPHD_SOURCE_DIR) / "scenarios/paper.toml"));
  const Scenario parsed = parse_scenario_toml(r.out, "stdout");
  EXPECT_EQ(parsed.targets.size(), 4u);
}

TEST(Cli, ScenarioShowDensePrintsTheShippedFile) {
  const auto dir = scratch_dir("show_dense");
  const auto r = run_cli("scenario show dense", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, read_text(std::filesystem::path(IMFPHD_SOURCE_DIR) / "scenarios/dense.toml"));
  const Scenario parsed = parse_scenario_toml(r.out, "stdout");
  EXPECT_EQ(parsed.model.clutter.rate, 60.0);
}

TEST(Cli, AnUnknownScenarioNameListsTheEmbeddedOnes) {
  const auto dir = scratch_dir("show_unknown");
  const auto r = run_cli("scenario show no-such-world", dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("paper, dense"), std::string::npos) << r.err;
}

TEST(Cli, SimulateTrackEvalPipelineFollowsTheTargets) {
  const auto dir = scratch_dir("pipeline");
  ASSERT_EQ(run_cli("simulate --scenario paper --seed 7 --run 0 --out " + dir.string(), dir).status, 0);
  const Truth truth = read_truth_csv(dir / "truth.csv", 100);
  const auto expected = simulate_run(paper_scenario(), 7, 0);
  ASSERT_EQ(truth.scan_count(), 100);
  EXPECT_EQ(truth.at(50).size(), expected.truth.at(50).size());
  const MeasurementHistory meas = read_measurements_csv(dir / "meas.csv", 100);
  for (int k = 1; k <= 100; ++k) EXPECT_EQ(meas.at(k), expected.measurements.at(k)) << "scan " << k;

  const auto est = dir / "est.csv";
  const auto t = run_cli("track --meas " + (dir / "meas.csv").string() +
                             " --scenario paper --filter gmphd-matched --out " + est.string(),
                         dir);
  ASSERT_EQ(t.status, 0) << t.err;
  EXPECT_EQ(read_text(est).rfind("k,px,vx,py,vy,label", 0), 0u);
  const auto e = run_cli("eval --truth " + (dir / "truth.csv").string() + " --est " + est.string() +
                             " --c 20 --p 1 --out " + (dir / "m.csv").string(),
                         dir);
  ASSERT_EQ(e.status, 0) << e.err;
  const auto pos = e.out.find("mean OSPA");
  ASSERT_NE(pos, std::string::npos) << e.out;
  const double ospa = std::stod(e.out.substr(pos + 9));
  EXPECT_GT(ospa, 0.5);
  EXPECT_LT(ospa, 12.0) << "an empty estimate would score 20";
  EXPECT_NE(read_text(dir / "m.csv").find("k,ospa,ospa_loc"), std::string::npos);
}

// Without --filter, track runs the library's default filter, the exact mixture GM-PHD.
TEST(Cli, TrackWithoutAFilterRunsTheDefaultFilter) {
  const auto dir = scratch_dir("trackdefault");
  ASSERT_EQ(run_cli("simulate --scenario paper --seed 3 --run 0 --out " + dir.string(), dir).status, 0);
  const std::string meas = (dir / "meas.csv").string();
  ASSERT_EQ(run_cli("track --meas " + meas + " --out " + (dir / "default.csv").string(), dir).status, 0);
  ASSERT_EQ(
      run_cli("track --meas " + meas + " --filter mixture-gmphd --out " + (dir / "mixture.csv").string(), dir)
          .status,
      0);
  ASSERT_EQ(
      run_cli("track --meas " + meas + " --filter imf-gmphd --out " + (dir / "imf.csv").string(), dir).status,
      0);
  EXPECT_EQ(default_filter_kind(), FilterKind::kMixtureGmPhd);
  EXPECT_EQ(read_text(dir / "default.csv"), read_text(dir / "mixture.csv"));
  EXPECT_NE(read_text(dir / "default.csv"), read_text(dir / "imf.csv"));
}

TEST(Cli, BadMeasurementFileIsRejectedWithPositionAndNoOutput) {
  const auto dir = scratch_dir("badmeas");
  const auto meas = dir / "meas.csv";
  write_text(meas, "k,x,y\n1,2,3\n2,abc,4\n");
  const auto r = run_cli(
      "track --meas " + meas.string() + " --filter imf-gmphd --out " + (dir / "est.csv").string(), dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find(meas.string() + ":3:3:"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "est.csv"));
}

// `--scenario paper` names the embedded scenario even beside a file called paper, and says so.
TEST(Cli, ThePaperNameSaysWhenItShadowsAFileOfThatName) {
  const auto dir = scratch_dir("papershadow");
  const auto alone = run_cli("scenario show paper", dir, dir);
  EXPECT_EQ(alone.status, 0);
  EXPECT_EQ(alone.err, "");
  write_text(dir / "paper", "not a scenario\n");
  const auto shadowed = run_cli("scenario show paper", dir, dir);
  EXPECT_EQ(shadowed.status, 0) << shadowed.err;
  EXPECT_EQ(shadowed.out, alone.out);
  EXPECT_NE(
      shadowed.err.find(
          "note: scenario show paper is the embedded paper scenario, not the file 'paper' in this folder "
          "(pass ./paper to read the file)"),
      std::string::npos)
      << shadowed.err;
  const auto file = run_cli("scenario show ./paper", dir, dir);
  EXPECT_EQ(file.status, 1);
  EXPECT_NE(file.err.find("./paper:1:"), std::string::npos) << file.err;
}

// A scan beyond K names where K came from: with no --scenario it is the default scenario's.
TEST(Cli, AScanBeyondKSaysWhereKCameFrom) {
  const auto dir = scratch_dir("scanbeyondk");
  const auto meas = dir / "meas.csv", truth = dir / "truth.csv", est = dir / "est.csv";
  write_text(meas, "k,x,y\n1,2,3\n150,2,3\n");
  write_text(truth, "k,id,px,vx,py,vy\n1,1,0,0,0,0\n120,1,1,0,1,0\n");
  write_text(est, "k,x,y\n1,0,0\n");
  const auto track = run_cli("track --meas " + meas.string() + " --out " + (dir / "out.csv").string(), dir);
  EXPECT_EQ(track.status, 1);
  EXPECT_NE(track.err.find(meas.string() + ":3:1: k = 150 is outside 1..K (K = 100 scans, from --scenario "
                                           "paper, the default)"),
            std::string::npos)
      << track.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.csv"));
  const auto named = run_cli("track --meas " + meas.string() + " --scenario paper", dir);
  EXPECT_NE(named.err.find("(K = 100 scans, from --scenario paper)"), std::string::npos) << named.err;
  const auto eval = run_cli("eval --truth " + truth.string() + " --est " + est.string() + " --scans 50", dir);
  EXPECT_EQ(eval.status, 1);
  EXPECT_NE(eval.err.find(truth.string() + ":3:1: k = 120 is outside 1..K (K = 50 scans, from --scans)"),
            std::string::npos)
      << eval.err;
}

// eval's default output lies next to --est, which a pipe or a device does not have.
TEST(Cli, EvalOfAPipeNeedsOut) {
  const auto dir = scratch_dir("evalpipe");
  const auto truth = dir / "truth.csv";
  write_text(truth, "k,id,px,vx,py,vy\n1,1,0,0,0,0\n");
  const auto r = run_cli("eval --truth " + truth.string() + " --est /dev/stdin --scans 2", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--out: needed: --est '/dev/stdin' is not a regular file"), std::string::npos)
      << r.err;
}

TEST(Cli, EveryDocumentedBadInputIsRejected) {
  const auto dir = scratch_dir("badinputs");
  struct Case {
    std::string name, text, where;
  };
  const Case cases[] = {
      {"missing-column", "k,x\n1,2\n", ":1:1:"},
      {"non-numeric", "k,x,y\n1,2,zz\n", ":2:5:"},
      {"nan", "k,x,y\n1,nan,2\n", ":2:3:"},
      {"inf", "k,x,y\n1,2,inf\n", ":2:5:"},
      {"k-out-of-range", "k,x,y\n101,2,3\n", ":2:1:"},
      {"k-zero", "k,x,y\n0,2,3\n", ":2:1:"},
      {"unsorted", "k,x,y\n3,2,3\n2,2,3\n", ":3:1:"},
      {"short-row", "k,x,y\n1,2\n", ":2:"},
  };
  for (const auto& c : cases) {
    const auto meas = dir / (c.name + ".csv");
    write_text(meas, c.text);
    const auto r = run_cli(
        "track --meas " + meas.string() + " --filter gmphd-matched --out " + (dir / "e.csv").string(), dir);
    EXPECT_EQ(r.status, 1) << c.name;
    EXPECT_NE(r.err.find(meas.string() + c.where), std::string::npos) << c.name << ": " << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "e.csv")) << c.name;
  }
}

TEST(Cli, UnknownFilterAndScenarioAreClearErrors) {
  const auto dir = scratch_dir("unknown");
  write_text(dir / "meas.csv", "k,x,y\n");
  auto r = run_cli("track --meas " + (dir / "meas.csv").string() + " --filter kalman", dir);
  EXPECT_EQ(r.status, 2);  // a bad option value, named as the others are
  EXPECT_NE(r.err.find("--filter: unknown filter 'kalman'"), std::string::npos) << r.err;
  r = run_cli("run --filters imf-gmphd,kalman --runs 1 --out " + (dir / "run").string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--filters: unknown filter 'kalman'"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "run"));
  r = run_cli("simulate --scenario nosuch.toml --out " + dir.string(), dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("nosuch.toml"), std::string::npos) << r.err;
  r = run_cli("eval --truth x.csv", dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("--est"), std::string::npos) << r.err;
}

TEST(Cli, BadScenarioFileNamesLineAndColumn) {
  const auto dir = scratch_dir("badscenario");
  std::string text = read_text(std::filesystem::path(IMFPHD_SOURCE_DIR) / "scenarios/paper.toml");
  const auto pos = text.find("p_D = 0.98");
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, 10, "p_D = 1.98");
  write_text(dir / "bad.toml", text);
  const auto r =
      run_cli("simulate --scenario " + (dir / "bad.toml").string() + " --out " + (dir / "o").string(), dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("bad.toml:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("p_D"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "o" / "truth.csv"));
}

// The library takes a 1-D sensor, but meas.csv holds (x, y): the command line says so at
// measurement.H before it writes anything, and `scenario show` still prints the file.
TEST(Cli, AScenarioTheCsvFilesCannotHoldIsRejectedAtItsMatrix) {
  const auto dir = scratch_dir("shape");
  std::string text = read_text(std::filesystem::path(IMFPHD_SOURCE_DIR) / "scenarios/paper.toml");
  const auto replace = [&text](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  replace("H = [\n  [1.0, 0.0, 0.0, 0.0],\n  [0.0, 0.0, 1.0, 0.0],\n]", "H = [[1.0, 0.0, 0.0, 0.0]]");
  replace("mu = [0.0, 0.0]\nR_diag = [0.01, 0.01]", "mu = [0.0]\nR_diag = [0.01]");
  replace("mu = [0.0, 0.0]\nR_diag = [100.0, 100.0]", "mu = [0.0]\nR_diag = [100.0]");
  replace("lower = [0.0, 0.0]\nupper = [200.0, 200.0]", "lower = [0.0]\nupper = [200.0]");
  write_text(dir / "one_d.toml", text);
  ASSERT_NO_THROW(parse_scenario_toml(text, "one_d.toml"));
  const auto H_at = static_cast<std::ptrdiff_t>(text.find("[[1.0, 0.0"));
  const std::string where =
      "one_d.toml:" + std::to_string(1 + std::count(text.begin(), text.begin() + H_at, '\n'));
  for (const std::string& command : {"simulate --out " + (dir / "o").string(),
                                     "run --runs 1 --no-figures --out " + (dir / "r").string()}) {
    const auto r = run_cli(command + " --scenario " + (dir / "one_d.toml").string(), dir);
    EXPECT_NE(r.status, 0) << command;
    EXPECT_NE(r.err.find(where), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("measurement.H has 1 rows"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "o"));
  EXPECT_FALSE(std::filesystem::exists(dir / "r" / "summary.md"));
  const auto shown = run_cli("scenario show " + (dir / "one_d.toml").string(), dir);
  EXPECT_EQ(shown.status, 0) << shown.err;
  // eval reads only K from the scenario, so its shape does not matter (the paper's K = 100).
  write_text(dir / "truth.csv", "k,id,px,vx,py,vy\n100,1,0,0,0,0\n");
  write_text(dir / "est.csv", "k,px,py\n100,0,0\n");
  const auto eval =
      run_cli("eval --truth " + (dir / "truth.csv").string() + " --est " + (dir / "est.csv").string() +
                  " --scenario " + (dir / "one_d.toml").string() + " --out " + (dir / "m.csv").string(),
              dir);
  EXPECT_EQ(eval.status, 0) << eval.err;
  EXPECT_NE(eval.out.find("scans 100"), std::string::npos) << eval.out;
}

TEST(Cli, FitNoisePrintsAScenarioNoiseBlock) {
  const auto dir = scratch_dir("fitnoise");
  Rng rng(3);
  const Matrix samples = MixtureSampler(paper_scenario().model.measurement.noise).samples(rng, 4000);
  std::string text = "x,y\n";
  for (Eigen::Index i = 0; i < samples.rows(); ++i)
    text += std::to_string(samples(i, 0)) + "," + std::to_string(samples(i, 1)) + "\n";
  write_text(dir / "s.csv", text);
  const auto r =
      run_cli("fit-noise " + (dir / "s.csv").string() + " --max-components 3 --zero-mean --seed 2", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  // The printed block must be accepted as the noise of a scenario.
  std::string scenario = read_text(std::filesystem::path(IMFPHD_SOURCE_DIR) / "scenarios/paper.toml");
  const auto begin = scenario.find("[[noise]]");
  const auto end = scenario.find("[clutter]");
  ASSERT_NE(begin, std::string::npos);
  scenario.replace(begin, end - begin, r.out.substr(r.out.find("[[noise]]")) + "\n");
  const Scenario s = parse_scenario_toml(scenario, "fitted");
  ASSERT_EQ(s.model.measurement.noise.size(), 2u);
  EXPECT_NEAR(s.model.measurement.noise.components[0].weight, 0.7, 0.03);
}

// Regression: on eight samples every L above 1 collapsed to the one-component fit, and its BIC was
// printed as "BIC with 4 components" without a word.
TEST(Cli, FitNoiseSaysWhenAFitKeptFewerComponentsThanItsLine) {
  const auto dir = scratch_dir("fitnoise_kept");
  write_text(dir / "s.csv", "x\n-0.155\n-0.532\n1.030\n0.907\n0.412\n-0.977\n0.288\n0.211\n");
  const auto r = run_cli("fit-noise " + (dir / "s.csv").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("# BIC with 1 component: "), std::string::npos) << r.out;
  const auto line_of = [&](std::size_t L) {
    const auto at = r.out.find("# BIC with " + std::to_string(L) + " components: ");
    return at == std::string::npos ? std::string() : r.out.substr(at, r.out.find('\n', at) - at);
  };
  EXPECT_EQ(line_of(1).find("kept"), std::string::npos) << line_of(1);
  for (std::size_t L = 2; L <= 4; ++L)
    EXPECT_NE(line_of(L).find("(the fit kept 1: the others lost their support)"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace imfphd
