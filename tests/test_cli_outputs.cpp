// What the commands leave on disk and on stderr: all outputs of a command or none, a reused `run`
// folder without the earlier run's leftovers (and with every file imfphd did not write), notes on
// stderr only when it is a terminal, and `track` reproducing `run`'s estimates.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_harness.hpp"
#include "figures.hpp"

namespace imfphd {
namespace {

namespace fs = std::filesystem;
using testing::read_text;
using testing::run_cli;
using testing::scratch_dir;
using testing::write_text;

const fs::path kPaperToml = fs::path(IMFPHD_SOURCE_DIR) / "scenarios/paper.toml";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

// The paper scenario with the true noise (no fit) and few particles: the same checks, faster.
fs::path quick_scenario(const fs::path& dir) {
  std::string text = replaced(read_text(kPaperToml), "oracle = false", "oracle = true");
  text = replaced(text, "particles_per_target = 10000", "particles_per_target = 200");
  text = replaced(text, "birth_particles_per_component = 5000", "birth_particles_per_component = 100");
  const auto path = dir / "quick.toml";
  write_text(path, text);
  return path;
}

// Every file under dir, relative and sorted, leaving out the harness's stdout.txt and stderr.txt.
std::vector<std::string> files_under(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    const std::string name = entry.path().lexically_relative(dir).generic_string();
    if (name != "stdout.txt" && name != "stderr.txt" && name != "quick.toml") names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

bool have_gnuplot() {
  return cli::find_program("gnuplot").has_value();
}

// gnuplot is started from a scratch folder, so a program found through a relative PATH entry is
// handed out as an absolute path (relative, the start failed with no message and no figure).
TEST(CliOutputs, AProgramOnARelativePathEntryIsFoundAsAnAbsolutePath) {
  const auto dir = scratch_dir("outputs-relative-path");
  fs::create_directories(dir / "relbin");
  write_text(dir / "relbin" / "someprogram", "#!/bin/sh\n");
  fs::permissions(dir / "relbin" / "someprogram", fs::perms::owner_all);
  const fs::path before = fs::current_path();
  const char* old_path = std::getenv("PATH");
  const std::string saved = old_path != nullptr ? old_path : "";
  fs::current_path(dir);
  ::setenv("PATH", "relbin", 1);
  const auto found = cli::find_program("someprogram");
  ::setenv("PATH", saved.c_str(), 1);
  fs::current_path(before);
  ASSERT_TRUE(found.has_value());
  EXPECT_TRUE(found->is_absolute()) << found->string();
  EXPECT_TRUE(fs::equivalent(*found, dir / "relbin" / "someprogram"));
  fs::remove_all(dir);
}

TEST(CliOutputs, SimulateReplacesNeitherFileWhenOneCannotBeWritten) {
  const auto dir = scratch_dir("outputs-simulate");
  fs::create_directories(dir / "sd" / "meas.csv");
  write_text(dir / "sd" / "truth.csv", "OLD\n");
  const auto r = run_cli("simulate --out " + (dir / "sd").string(), dir);
  EXPECT_EQ(r.status, 2) << "a folder where an output file goes is a bad --out";
  EXPECT_NE(r.err.find("--out: '" + (dir / "sd" / "meas.csv").string() + "' is a folder"), std::string::npos)
      << r.err;
  EXPECT_EQ(read_text(dir / "sd" / "truth.csv"), "OLD\n");
  EXPECT_EQ(files_under(dir / "sd"), (std::vector<std::string>{"meas.csv", "truth.csv"}));
}

TEST(CliOutputs, RunChecksItsOutputsBeforeTheExperimentAndLeavesTheFolderAlone) {
  const auto dir = scratch_dir("outputs-run-check");
  const fs::path scenario = quick_scenario(dir);
  fs::create_directories(dir / "rr" / "summary.md");
  auto r = run_cli("run --scenario " + scenario.string() +
                       " --runs 2 --filters imf-gmphd,gmphd-matched --out " + (dir / "rr").string(),
                   dir);
  EXPECT_EQ(r.status, 2) << "a folder where an output file goes is a bad --out";
  EXPECT_NE(r.err.find("--out: '" + (dir / "rr" / "summary.md").string() + "' is a folder"),
            std::string::npos)
      << r.err;
  EXPECT_TRUE(r.out.empty()) << "failed before the experiment: " << r.out;
  EXPECT_EQ(files_under(dir / "rr"), std::vector<std::string>{"summary.md"});

  // A folder inside the run folder that is a file (a filter's folder).
  fs::remove_all(dir / "rr");
  fs::create_directories(dir / "rr");
  write_text(dir / "rr" / "imf-gmphd", "mine\n");
  r = run_cli(
      "run --scenario " + scenario.string() + " --runs 1 --filters imf-gmphd --out " + (dir / "rr").string(),
      dir);
  EXPECT_EQ(r.status, 2) << "a file where a folder of an output goes is a bad --out";
  EXPECT_NE(r.err.find("--out: '" + (dir / "rr" / "imf-gmphd").string() + "' is a file, where a folder of"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(files_under(dir / "rr"), std::vector<std::string>{"imf-gmphd"});

  write_text(dir / "afile", "mine\n");
  r = run_cli("run --scenario " + scenario.string() + " --runs 1 --out " + (dir / "afile").string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--out: '" + (dir / "afile").string() + "' exists and is not a folder"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(read_text(dir / "afile"), "mine\n");
  // A file on the way to the folder: as bad (it had status 1).
  r = run_cli("run --scenario " + scenario.string() + " --runs 1 --out " + (dir / "afile" / "sub").string(),
              dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("--out: '" + (dir / "afile").string() + "' is a file"), std::string::npos) << r.err;
  EXPECT_EQ(read_text(dir / "afile"), "mine\n");
}

TEST(CliOutputs, ReusedRunFolderKeepsNoLeftoverOfTheEarlierRunButKeepsOtherFiles) {
  const auto dir = scratch_dir("outputs-run-reuse");
  const fs::path scenario = quick_scenario(dir);
  const fs::path out = dir / "out";
  const std::string base = "run --scenario " + scenario.string() + " --runs 1 --out " + out.string();
  ASSERT_EQ(run_cli(base + " --filters gmphd-matched,imf-gmphd,smc-phd", dir).status, 0);
  ASSERT_TRUE(fs::exists(out / "smc-phd" / "per_scan.csv"));
  write_text(out / "notes.txt", "mine\n");
  write_text(out / "figures" / "mine.png", "mine\n");
  write_text(out / "smc-phd" / "mine.csv", "mine\n");

  const auto r = run_cli(base + " --filters imf-gmphd --no-figures", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto files = files_under(out);
  const auto has = [&files](const std::string& name) {
    return std::find(files.begin(), files.end(), name) != files.end();
  };
  // The earlier run's files this run does not write are gone ...
  for (const std::string gone :
       {"gmphd-matched", "gmphd-matched/per_scan.csv", "smc-phd/per_scan.csv", "first_run/gmphd-matched",
        "first_run/smc-phd/est.csv", "figures/ospa.png", "figures/ospa.svg", "figures/trajectories.png"})
    EXPECT_FALSE(has(gone)) << gone;
  // ... the files imfphd did not write are all kept ...
  for (const std::string kept : {"notes.txt", "figures/mine.png", "smc-phd/mine.csv"})
    EXPECT_TRUE(has(kept)) << kept;
  // ... and run_info.json lists exactly the run's files.
  const auto info = nlohmann::json::parse(read_text(out / "run_info.json"));
  std::vector<std::string> listed = info.at("files").get<std::vector<std::string>>();
  for (const std::string& name : listed) EXPECT_TRUE(fs::is_regular_file(out / name)) << name;
  listed.insert(listed.end(), {"notes.txt", "figures/mine.png", "smc-phd/mine.csv"});
  std::vector<std::string> regular;
  for (const std::string& name : files)
    if (fs::is_regular_file(out / name)) regular.push_back(name);
  std::sort(listed.begin(), listed.end());
  EXPECT_EQ(regular, listed);
  EXPECT_TRUE(has("figures/ospa.dat"));
  EXPECT_FALSE(has("figures/ospa.png"));
}

// A link put in place of a filter's folder leads outside the run folder: the earlier run's files
// are looked for through real folders only, so a file of the same name out there is kept (it was
// removed).
TEST(CliOutputs, ALeftoverIsNeverRemovedThroughALinkedFolder) {
  const auto dir = scratch_dir("outputs-run-link");
  const fs::path scenario = quick_scenario(dir);
  const fs::path out = dir / "out";
  const std::string base =
      "run --scenario " + scenario.string() + " --runs 1 --no-figures --out " + out.string() + " --filters ";
  ASSERT_EQ(run_cli(base + "imf-gmphd,gmphd-matched", dir).status, 0);
  fs::create_directories(dir / "elsewhere");
  write_text(dir / "elsewhere" / "per_scan.csv", "mine\n");
  fs::remove_all(out / "imf-gmphd");
  fs::create_directory_symlink(dir / "elsewhere", out / "imf-gmphd");
  const auto r = run_cli(base + "gmphd-matched", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(read_text(dir / "elsewhere" / "per_scan.csv"), "mine\n");
  fs::remove_all(dir);
}

// In a particle sweep without imf-gmphd the estimates figure shows the first entry, named as the
// entry is (smc-phd-rho<N>), not by its filter kind alone.
TEST(CliOutputs, TheEstimatesFigureNamesTheSweepsEntry) {
  const auto dir = scratch_dir("outputs-sweep-name");
  const fs::path scenario = quick_scenario(dir);
  const auto r = run_cli("run --scenario " + scenario.string() +
                             " --runs 1 --no-figures --filters smc-phd --smc-particles 20,40 --out " +
                             (dir / "out").string(),
                         dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string script = read_text(dir / "out" / "figures" / "estimates.gp");
  EXPECT_NE(script.find("smc-phd-rho20 position estimates"), std::string::npos) << script;
  fs::remove_all(dir);
}

TEST(CliOutputs, NotesGoToStderrOnlyWhenItIsATerminal) {
  const auto dir = scratch_dir("outputs-stderr");
  const fs::path scenario = quick_scenario(dir);
  auto r = run_cli("simulate --out " + (dir / "sim").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot is not on PATH: the figures' notes cannot be checked";
  r = run_cli("bench --tiles 1 --scans 2 --min-time 0 --out " + (dir / "bench" / "bench.json").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_TRUE(fs::is_regular_file(dir / "bench" / "bench.png"));
  // One filter: the tradeoff figure has a single x value, which gnuplot warns about unless given a range.
  r = run_cli(
      "run --scenario " + scenario.string() + " --runs 2 --filters imf-gmphd --out " + (dir / "t2").string(),
      dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const std::string tradeoff = read_text(dir / "t2" / "figures" / "tradeoff.gp");
  EXPECT_NE(tradeoff.find("set xrange ["), std::string::npos);
  EXPECT_TRUE(fs::is_regular_file(dir / "t2" / "figures" / "tradeoff.png"));
  // The filters' labels go above and below their points by turns (IMF and the exact mixture filter,
  // of about the same cost and accuracy, printed one over the other).
  EXPECT_NE(tradeoff.find("every 2::0 using 1:2:3 with labels offset 0,1"), std::string::npos) << tradeoff;
  EXPECT_NE(tradeoff.find("every 2::1 using 1:2:3 with labels offset 0,-1"), std::string::npos) << tradeoff;
}

// A world with nothing in it (no target, no birth, no clutter: all allowed) still gets every
// figure: gnuplot cannot autoscale a plot without a point, so such a plot is given its axes.
TEST(CliOutputs, AnEmptyWorldStillGetsEveryFigure) {
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot is not on PATH: no figures to check";
  const auto dir = scratch_dir("outputs-empty-world");
  std::string text = read_text(quick_scenario(dir));
  for (const std::string block : {"[[birth]]", "[[target]]"})
    for (auto pos = text.find(block); pos != std::string::npos; pos = text.find(block))
      text.erase(pos, text.find("\n\n", pos) + 2 - pos);
  text = replaced(text, "scans = 100", "target = []\nbirth = []\nscans = 3");
  text = replaced(text, "rate = 10.0", "rate = 0.0");
  write_text(dir / "empty.toml", text);
  const auto r = run_cli("run --scenario " + (dir / "empty.toml").string() +
                             " --runs 2 --filters gmphd-nominal,imf-gmphd --out " + (dir / "run").string(),
                         dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  for (const char* figure : {"trajectories", "estimates", "ospa", "cardinality", "tradeoff"})
    EXPECT_TRUE(fs::is_regular_file(dir / "run" / "figures" / (std::string(figure) + ".png"))) << figure;
  EXPECT_NE(read_text(dir / "run" / "figures" / "estimates.gp").find("set xrange [0:1]"), std::string::npos);
}

TEST(CliOutputs, SimulateThenTrackReproducesRunsFirstRunForEveryFilter) {
  const auto dir = scratch_dir("outputs-reproduce");
  const fs::path scenario = quick_scenario(dir);
  const std::string s = " --scenario " + scenario.string();
  ASSERT_EQ(
      run_cli("run" + s + " --seed 4 --runs 2 --no-figures --out " + (dir / "run").string(), dir).status, 0);
  ASSERT_EQ(run_cli("simulate" + s + " --seed 4 --run 0 --out " + (dir / "sim").string(), dir).status, 0);
  EXPECT_EQ(read_text(dir / "sim" / "meas.csv"), read_text(dir / "run" / "first_run" / "meas.csv"));
  for (const std::string filter : {"smc-phd", "imf-gmphd", "mixture-gmphd"}) {
    const fs::path est = dir / (filter + ".csv");
    const auto r = run_cli("track" + s + " --run 0 --filter " + filter + " --meas " +
                               (dir / "sim" / "meas.csv").string() + " --out " + est.string(),
                           dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(read_text(est), read_text(dir / "run" / "first_run" / filter / "est.csv")) << filter;
  }
  // --run defaults to 0; another run index draws other particles. A folder --out names that does
  // not exist yet is made, by track and eval as by run and simulate.
  ASSERT_EQ(run_cli("track" + s + " --filter smc-phd --meas " + (dir / "sim" / "meas.csv").string() +
                        " --out " + (dir / "made" / "default.csv").string(),
                    dir)
                .status,
            0);
  EXPECT_EQ(read_text(dir / "made" / "default.csv"), read_text(dir / "smc-phd.csv"));
  ASSERT_EQ(
      run_cli("eval --truth " + (dir / "sim" / "truth.csv").string() + " --est " +
                  (dir / "made" / "default.csv").string() + " --out " + (dir / "made2" / "m.csv").string(),
              dir)
          .status,
      0);
  EXPECT_TRUE(fs::is_regular_file(dir / "made2" / "m.csv"));
  ASSERT_EQ(run_cli("track" + s + " --run 1 --filter smc-phd --meas " + (dir / "sim" / "meas.csv").string() +
                        " --out " + (dir / "run1.csv").string(),
                    dir)
                .status,
            0);
  EXPECT_NE(read_text(dir / "run1.csv"), read_text(dir / "smc-phd.csv"));
}

// Runs `sh -c script` with the binary under test as $IMFPHD and stderr to dir/stderr.txt; the
// script redirects stdout itself. Returns the exit status.
int run_shell(const std::string& script, const fs::path& dir) {
  const std::string command = "IMFPHD='" + testing::cli_path() + "' sh -c \"" + script + "\" </dev/null 2>" +
                              (dir / "stderr.txt").string();
  const int raw = std::system(command.c_str());
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

// A result printed on stdout (scenario show, track without --out, fit-noise) that cannot be written
// whole, to a full disk, past a file size limit or to a closed stdout, is an error with a
// non-zero status, not a cut file with status 0.
TEST(CliOutputs, AResultOnStandardOutputThatCannotBeWrittenIsAnError) {
  const auto dir = scratch_dir("outputs-stdout");
  ASSERT_EQ(run_cli("simulate --out " + (dir / "sim").string(), dir).status, 0);
  const std::string track =
      "\\$IMFPHD track --filter gmphd-nominal --meas " + (dir / "sim" / "meas.csv").string();
  const std::vector<std::string> commands = {"\\$IMFPHD scenario show paper", track};
  for (const std::string& command : commands) {
    if (fs::exists("/dev/full")) {
      EXPECT_EQ(run_shell(command + " >/dev/full", dir), 1) << command;
      EXPECT_NE(read_text(dir / "stderr.txt").find("cannot write standard output"), std::string::npos)
          << read_text(dir / "stderr.txt");
    }
    // A 1-block file size limit (the signal it raises ignored, so that the write fails instead).
    EXPECT_EQ(run_shell("trap '' XFSZ; ulimit -f 1; " + command + " >" + (dir / "cut.txt").string(), dir), 1)
        << command;
    EXPECT_NE(read_text(dir / "stderr.txt").find("cannot write standard output"), std::string::npos)
        << read_text(dir / "stderr.txt");
    EXPECT_EQ(run_shell(command + " >&-", dir), 1) << command;
    // Written whole, the same command succeeds.
    EXPECT_EQ(run_shell(command + " >" + (dir / "whole.txt").string(), dir), 0) << command;
    EXPECT_GT(fs::file_size(dir / "whole.txt"), fs::file_size(dir / "cut.txt"));
  }
}

// A --out folder that could not be created (a name longer than the file system allows) is found
// before the experiment runs, not after it.
TEST(CliOutputs, RunRejectsAnOutputFolderItCannotCreateBeforeTheExperiment) {
  const auto dir = scratch_dir("outputs-run-name");
  const fs::path scenario = quick_scenario(dir);
  const auto r = run_cli("run --scenario " + scenario.string() + " --runs 2 --filters imf-gmphd --out " +
                             (dir / std::string(300, 'a')).string(),
                         dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("File name too long"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("filesystem error"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << "failed before the experiment: " << r.out;
}

// An earlier run listed a file at the path the scenario is now read from; the new run does not
// write that file, but it must not remove it as the earlier run's leftover either.
TEST(CliOutputs, ARunNeverRemovesItsOwnScenarioAsALeftover) {
  const auto dir = scratch_dir("outputs-run-input");
  const fs::path scenario = quick_scenario(dir);
  const fs::path out = dir / "out";
  ASSERT_EQ(run_cli("run --scenario " + scenario.string() +
                        " --runs 1 --no-figures --filters gmphd-matched,imf-gmphd --out " + out.string(),
                    dir)
                .status,
            0);
  const fs::path moved = out / "imf-gmphd" / "per_scan.csv";
  fs::copy_file(scenario, moved, fs::copy_options::overwrite_existing);
  const auto r = run_cli("run --scenario " + moved.string() +
                             " --runs 1 --no-figures --filters gmphd-matched --out " + out.string(),
                         dir);
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_TRUE(fs::exists(moved));
  EXPECT_EQ(read_text(moved), read_text(scenario));
  EXPECT_FALSE(fs::exists(out / "first_run" / "imf-gmphd")) << "the other leftovers still go";
}

}  // namespace
}  // namespace imfphd
