// Bad input through the command line: every malformed file is accepted where a user would expect
// it (CRLF, BOM, extra columns in est.csv) or rejected with file:line:column, exit status 1 and no
// output file (an existing output file is left exactly as it was). tests/test_cli.cpp covers the
// basic meas.csv cases (missing column, text, NaN, Inf, k out of range, unsorted, short row).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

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

const fs::path kPaperToml = fs::path(IMFPHD_SOURCE_DIR) / "scenarios/paper.toml";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

// The paper scenario with the filters handed the true noise (no fitting: faster, same checks).
fs::path oracle_scenario(const fs::path& dir) {
  const auto path = dir / "oracle.toml";
  write_text(path, replaced(read_text(kPaperToml), "oracle = false", "oracle = true"));
  return path;
}

// 1-based line of the first occurrence of `needle` in `text`.
std::size_t line_of(const std::string& text, const std::string& needle) {
  const auto pos = text.find(needle);
  EXPECT_NE(pos, std::string::npos) << needle;
  return 1 + static_cast<std::size_t>(
                 std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(pos), '\n'));
}

constexpr const char* kOldContent = "previous content\n";

struct Rejection {
  std::string name;
  std::string text;
  std::string where;    // ":line:column:" expected after the file name
  std::string message;  // a phrase of the message
};

// Runs `command_for(input, output)` on each case; the output file holds kOldContent beforehand.
template <typename Command>
void expect_rejections(const fs::path& dir, const std::vector<Rejection>& cases, Command command_for) {
  for (const auto& c : cases) {
    const auto input = dir / (c.name + ".csv");
    const auto output = dir / (c.name + ".out.csv");
    write_text(input, c.text);
    write_text(output, kOldContent);
    const auto r = run_cli(command_for(input, output), dir);
    EXPECT_EQ(r.status, 1) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(input.string() + c.where), std::string::npos) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.name << ": " << r.err;
    EXPECT_EQ(read_text(output), kOldContent) << c.name << ": output touched";
    EXPECT_TRUE(r.out.empty()) << c.name << ": " << r.out;
    // No temporary left behind next to the output.
    std::size_t files = 0;
    for (const auto& entry : fs::directory_iterator(dir))
      files += entry.path().filename().string().starts_with(output.filename().string()) ? 1 : 0;
    EXPECT_EQ(files, 1u) << c.name;
  }
}

TEST(CliRobustness, MalformedMeasurementFilesAreRejectedAtTheirPositionLeavingTheOutputAlone) {
  const auto dir = scratch_dir("robust-meas");
  const auto scenario = oracle_scenario(dir);
  const std::vector<Rejection> cases = {
      {"empty-file", "", ":1:1:", "empty file"},
      {"extra-field", "k,x,y\n1,2,3,4\n", ":2:7:", "expected 3 fields, found 4"},
      {"truncated-line", "k,x,y\n1,2,3\n2,5", ":3:4:", "truncated"},
      {"extra-header-column", "k,x,y,z\n1,2,3,4\n", ":1:7:", "unexpected column 'z'"},
      {"missing-header-column", "k,y\n1,3\n", ":1:1:", "missing required column 'x'"},
      {"no-header", "1,2,3\n", ":1:", "column"},
      {"text-in-k", "k,x,y\n1,2,3\none,2,3\n", ":3:1:", "integer"},
      {"fractional-k", "k,x,y\n1.5,2,3\n", ":2:1:", "integer"},
      {"trailing-text", "k,x,y\n1,2,3abc\n", ":2:5:", "not a number"},
      {"NaN-mixed-case", "k,x,y\n1,NaN,3\n", ":2:3:", "NaN or infinity"},
      {"minus-infinity", "k,x,y\n1,2,-infinity\n", ":2:5:", "NaN or infinity"},
      {"enormous-number", "k,x,y\n1,1e400,3\n", ":2:3:", "out of the range of double"},
      {"enormous-k", "k,x,y\n99999999999999999999999,1,2\n", ":2:1:", "out of range"},
      {"negative-k", "k,x,y\n-1,1,2\n", ":2:1:", "k"},
      {"unsorted-after-crlf", "k,x,y\r\n2,1,2\r\n1,1,2\r\n", ":3:1:", "k"},
      {"bom-then-bad", "\xEF\xBB\xBFk,x,y\n1,\xC3\xA9,2\n", ":2:3:", "not a number"},
  };
  expect_rejections(dir, cases, [&](const fs::path& in, const fs::path& out) {
    return "track --meas " + in.string() + " --scenario " + scenario.string() +
           " --filter gmphd-matched --out " + out.string();
  });
}

TEST(CliRobustness, MeasurementFilesWithBomCrlfBlankLinesAndHeaderOnlyAreAccepted) {
  const auto dir = scratch_dir("robust-meas-ok");
  const auto scenario = oracle_scenario(dir);
  const std::string plain = "k,x,y\n1,20,20\n2,21.5,21\n2,150,3\n5,25,24\n";
  const std::string awkward =
      "\xEF\xBB\xBF y , k ,x\r\n\r\n20,1,20\r\n 21 ,2, 21.5\r\n3,2,150\r\n\r\n24,5,+25";
  write_text(dir / "plain.csv", plain);
  write_text(dir / "awkward.csv", awkward);
  write_text(dir / "header-only.csv", "k,x,y\n");
  const auto track = [&](const std::string& name) {
    return run_cli("track --meas " + (dir / (name + ".csv")).string() + " --scenario " + scenario.string() +
                       " --filter imf-gmphd --out " + (dir / (name + ".est.csv")).string(),
                   dir);
  };
  for (const std::string name : {"plain", "awkward", "header-only"}) ASSERT_EQ(track(name).status, 0) << name;
  // Same measurements, same estimates.
  EXPECT_EQ(read_text(dir / "awkward.est.csv"), read_text(dir / "plain.est.csv"));
  EXPECT_EQ(read_text(dir / "header-only.est.csv").rfind("k,px,vx,py,vy,label", 0), 0u);
}

// A 1 GiB "line" costs no disk: the file is sparse (one seek past the header). The reader stops
// after 1 MiB, so the command fails at once with the line and the column where it stopped.
TEST(CliRobustness, GigabyteLineIsRejectedAfterTheLineLimit) {
  const auto dir = scratch_dir("robust-gigaline");
  const auto scenario = oracle_scenario(dir);
  const auto meas = dir / "huge.csv";
  {
    const int fd = ::open(meas.c_str(), O_CREAT | O_WRONLY | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    const std::string header = "k,x,y\n1,2,3\n";
    ASSERT_EQ(::write(fd, header.data(), header.size()), static_cast<ssize_t>(header.size()));
    ASSERT_EQ(::lseek(fd, off_t{1} << 30, SEEK_CUR),
              static_cast<off_t>(header.size() + (std::size_t{1} << 30)));
    ASSERT_EQ(::write(fd, "\n", 1), 1);
    ::close(fd);
  }
  ASSERT_GT(fs::file_size(meas), std::uintmax_t{1} << 30);
  const auto out = dir / "est.csv";
  const auto r = run_cli("track --meas " + meas.string() + " --scenario " + scenario.string() +
                             " --filter gmphd-matched --out " + out.string(),
                         dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find(meas.string() + ":3:1048577:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("line longer than 1048576 bytes"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

// Regression: a directory given as --meas once failed with libstdc++'s "basic_filebuf::underflow
// error reading the file: Is a directory", which did not name the file.
TEST(CliRobustness, UnreadableInputsAreNamed) {
  const auto dir = scratch_dir("robust-unreadable");
  const auto scenario = oracle_scenario(dir);
  fs::create_directories(dir / "a-directory.csv");
  for (const std::string& input : {(dir / "a-directory.csv").string(), (dir / "missing.csv").string()}) {
    const auto r = run_cli(
        "track --meas " + input + " --scenario " + scenario.string() + " --out " + (dir / "est.csv").string(),
        dir);
    EXPECT_EQ(r.status, 1) << input;
    EXPECT_NE(r.err.find(input), std::string::npos) << "BUG: error does not name the input: " << r.err;
    EXPECT_FALSE(fs::exists(dir / "est.csv"));
  }
}

TEST(CliRobustness, MalformedTruthAndEstimateFilesFailEvalWithoutMetricsFile) {
  const auto dir = scratch_dir("robust-eval");
  const std::string truth_ok = "k,id,px,vx,py,vy\n1,1,0,0,0,0\n2,1,1,0,1,0\n";
  const std::string est_ok = "k,px,py\n1,0,0\n2,1,1\n";
  write_text(dir / "truth-ok.csv", truth_ok);
  write_text(dir / "est-ok.csv", est_ok);
  const std::vector<Rejection> truth_cases = {
      {"truth-empty", "", ":1:1:", "empty file"},
      {"truth-missing-vy", "k,id,px,vx,py\n1,1,0,0,0\n", ":1:1:", "missing required column 'vy'"},
      {"truth-extra-column", "k,id,px,vx,py,vy,w\n", ":1:18:", "unexpected column 'w'"},
      {"truth-truncated", "k,id,px,vx,py,vy\n1,1,0,0,0,0\n2,1,0,0", ":3:8:", "truncated"},
      {"truth-duplicate-id", "k,id,px,vx,py,vy\n1,1,0,0,0,0\n1,1,0,0,0,0\n", ":3:3:", "duplicate target id"},
      {"truth-k-too-large", "k,id,px,vx,py,vy\n3,1,0,0,0,0\n", ":2:1:", "k"},
      {"truth-inf", "k,id,px,vx,py,vy\n1,1,0,inf,0,0\n", ":2:7:", "NaN or infinity"},
  };
  expect_rejections(dir, truth_cases, [&](const fs::path& in, const fs::path& out) {
    return "eval --truth " + in.string() + " --est " + (dir / "est-ok.csv").string() + " --scans 2 --out " +
           out.string();
  });
  const std::vector<Rejection> est_cases = {
      {"est-empty", "", ":1:1:", "empty file"},
      {"est-no-py", "k,px\n1,0\n", ":1:1:", "missing required column 'py'"},
      {"est-text", "k,px,py\n1,zero,0\n", ":2:3:", "not a number"},
      {"est-unsorted", "k,px,py\n2,0,0\n1,0,0\n", ":3:1:", "k"},
      {"est-extra-field", "k,px,py\n1,0,0,7\n", ":2:7:", "expected 3 fields, found 4"},
      {"est-nan-weight", "k,px,py,w\n1,0,0,nan\n", ":2:7:", "NaN or infinity"},
  };
  expect_rejections(dir, est_cases, [&](const fs::path& in, const fs::path& out) {
    return "eval --truth " + (dir / "truth-ok.csv").string() + " --est " + in.string() + " --scans 2 --out " +
           out.string();
  });
  // Estimates from another tool: extra columns and CRLF are fine.
  write_text(dir / "est-other.csv", "\xEF\xBB\xBFscore,k,py,px\r\n0.3,1,0,0\r\n0.9,2,1,1\r\n");
  const auto r =
      run_cli("eval --truth " + (dir / "truth-ok.csv").string() + " --est " +
                  (dir / "est-other.csv").string() + " --scans 2 --out " + (dir / "m.csv").string(),
              dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("mean OSPA"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir / "m.csv"));
}

TEST(CliRobustness, MalformedNoiseSampleFilesFailFitNoiseAtTheirPosition) {
  const auto dir = scratch_dir("robust-samples");
  const std::vector<Rejection> cases = {
      {"samples-empty", "", ":1:1:", "no samples"},
      {"samples-header-only", "x,y\n", ":2:1:", "no samples"},
      {"samples-ragged", "x,y\n1,2\n3\n", ":3:2:", "expected 2 fields, found 1"},
      {"samples-text", "x,y\n1,2\n3,four\n", ":3:3:", "not a number in column 'y'"},
      {"samples-nan", "1,2\nnan,3\n", ":2:1:", "NaN or infinity not allowed in column 'sample'"},
      {"samples-named-nan", "x,y\n1,2\n3,nan\n", ":3:3:", "NaN or infinity not allowed in column 'y'"},
      {"samples-enormous", "1,2\n1e999,3\n", ":2:1:", "out of the range"},
  };
  expect_rejections(dir, cases, [&](const fs::path& in, const fs::path&) {
    return "fit-noise " + in.string() + " --components 1";
  });
  // Too few samples for the fit: the message names the file they came from.
  write_text(dir / "two.csv", "x,y\n1,2\n3,4\n");
  const auto r = run_cli("fit-noise " + (dir / "two.csv").string() + " --components 1", dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find((dir / "two.csv").string() + ": "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("2 samples are too few"), std::string::npos) << r.err;
}

// A measurement file whose header line is missing, and a scenario path that is a folder, are
// reported as what they are (they once read as a duplicate column '1' and as a scenario
// without a 'name').
TEST(CliRobustness, MissingHeaderAndFolderScenarioAreNamedForWhatTheyAre) {
  const auto dir = scratch_dir("robust-misread");
  write_text(dir / "headerless.csv", "1,1,2\n2,3,4\n");
  auto r = run_cli("track --meas " + (dir / "headerless.csv").string() + " --out " + (dir / "e.csv").string(),
                   dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find((dir / "headerless.csv").string() + ":1:1: missing header line"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "e.csv"));
  fs::create_directories(dir / "folder.toml");
  for (const std::string& command : std::vector<std::string>{
           "scenario show ", "simulate --out " + (dir / "sim").string() + " --scenario "}) {
    r = run_cli(command + (dir / "folder.toml").string(), dir);
    EXPECT_EQ(r.status, 1) << command;
    EXPECT_NE(r.err.find((dir / "folder.toml").string() + ": cannot read scenario file: it is a directory"),
              std::string::npos)
        << command << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "sim" / "truth.csv"));
}

// eval scores K scans; when K comes from the default scenario and both files end well before
// it, a note on stderr says so (the empty scans after their end score 0 and dilute the means).
TEST(CliRobustness, EvalSaysWhereKComesFromWhenTheFilesEndBeforeIt) {
  const auto dir = scratch_dir("robust-eval-k");
  write_text(dir / "truth.csv", "k,id,px,vx,py,vy\n1,1,0,0,0,0\n2,1,0,0,0,0\n");
  write_text(dir / "est.csv", "k,px,py\n1,0,0\n3,5,5\n");
  const std::string files = "eval --truth " + (dir / "truth.csv").string() + " --est " +
                            (dir / "est.csv").string() + " --out " + (dir / "m.csv").string();
  auto r = run_cli(files, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("note: scoring K = 100 scans"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("last scan with a target or an estimate is 3"), std::string::npos) << r.err;
  r = run_cli(files + " --scans 3", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_NE(r.out.find("scans 3"), std::string::npos) << r.out;
}

// One edit of the shipped paper.toml per invalid value class; each must fail `simulate` with
// the file, the edited line, a column on that line, and no truth.csv or meas.csv written.
TEST(CliRobustness, InvalidScenarioValuesFailWithTheirLineAndColumn) {
  const auto dir = scratch_dir("robust-toml");
  const std::string paper = read_text(kPaperToml);
  struct Edit {
    std::string name, from, to, word;
    std::string at = "";  // text at the start of the reported line when it is not `to`
  };
  const Edit edits[] = {
      {"probability-above-one", "p_S = 0.99", "p_S = 1.5", "p_S"},
      {"probability-negative", "p_D = 0.98", "p_D = -0.1", "p_D"},
      {"gating-probability", "probability = 0.999", "probability = 1.0001", "probability"},
      {"covariance-negative", "R_diag = [0.01, 0.01]", "R_diag = [-0.01, 0.01]", "R_diag"},
      {"covariance-zero", "P_diag = [100.0, 100.0, 100.0, 100.0]", "P_diag = [100.0, 0.0, 100.0, 100.0]",
       "P_diag"},
      {"covariance-full-not-spd", "R_diag = [0.01, 0.01]", "R = [[1.0, 2.0], [2.0, 1.0]]", "R"},
      {"covariance-full-asymmetric", "R_diag = [0.01, 0.01]", "R = [[1.0, 0.5], [0.0, 1.0]]", "R"},
      {"weights-not-summing-to-one", "w = 0.7", "w = 0.6", "weight", "[[noise]]"},
      {"negative-scans", "scans = 100", "scans = -100", "scans"},
      {"negative-max-components", "max_components = 100", "max_components = -1", "max_components"},
      {"negative-particles", "particles_per_target = 10000", "particles_per_target = -5",
       "particles_per_target"},
      {"negative-clutter-rate", "rate = 10.0", "rate = -1.0", "rate"},
      {"unknown-key", "p_D = 0.98", "p_D = 0.98\ncolour = \"red\"", "colour", "colour"},
      {"misspelt-table", "[gating]", "[gatting]", "gatting"},
      {"wrong-type-string", "rate = 10.0", "rate = \"ten\"", "rate"},
      {"wrong-type-bool", "scans = 100", "scans = true", "scans"},
      {"wrong-type-array", "p_D = 0.98", "p_D = [0.98]", "p_D"},
      {"wrong-type-float-count", "max_components = 100", "max_components = 100.5", "max_components"},
      {"nan-value", "p_D = 0.98", "p_D = nan", "p_D"},
      {"inf-mean", "mu = [0.0, 0.0]", "mu = [inf, 0.0]", "mu"},
      {"wrong-dimension", "R_diag = [0.01, 0.01]", "R_diag = [0.01, 0.01, 0.01]", "R_diag"},
      {"syntax-error", "p_D = 0.98", "p_D = = 0.98", ""},
  };
  for (const auto& e : edits) {
    const std::string text = replaced(paper, e.from, e.to);
    const auto file = dir / (e.name + ".toml");
    write_text(file, text);
    const auto out = dir / ("out-" + e.name);
    const auto r = run_cli("simulate --scenario " + file.string() + " --out " + out.string(), dir);
    EXPECT_EQ(r.status, 1) << e.name;
    const std::string at_text = e.at.empty() ? e.to : e.at;
    const std::string prefix = file.string() + ":" + std::to_string(line_of(text, at_text)) + ":";
    const auto at = r.err.find(prefix);
    EXPECT_NE(at, std::string::npos) << e.name << ": " << r.err;
    if (at != std::string::npos) {
      const std::size_t column = std::stoul(r.err.substr(at + prefix.size()));
      EXPECT_GE(column, 1u) << e.name << ": " << r.err;
      const std::string line_text = at_text.substr(0, at_text.find('\n'));
      EXPECT_LE(column, line_text.size() + 1) << e.name << ": " << r.err;
    }
    EXPECT_NE(r.err.find(e.word), std::string::npos) << e.name << ": " << r.err;
    EXPECT_FALSE(fs::exists(out / "truth.csv")) << e.name;
    EXPECT_FALSE(fs::exists(out / "meas.csv")) << e.name;
  }
}

TEST(CliRobustness, ScenarioFilesWithCrlfOrBomReadLikeThePlainFile) {
  const auto dir = scratch_dir("robust-toml-ok");
  const std::string paper = read_text(kPaperToml);
  std::string crlf;
  for (const char c : paper) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  write_text(dir / "crlf.toml", crlf);
  write_text(dir / "bom.toml", "\xEF\xBB\xBF" + paper);
  for (const std::string name : {"crlf", "bom"}) {
    const auto r = run_cli("scenario show " + (dir / (name + ".toml")).string(), dir);
    ASSERT_EQ(r.status, 0) << name << ": " << r.err;
    EXPECT_EQ(r.out, paper) << name;
  }
  write_text(dir / "empty.toml", "");
  const auto r =
      run_cli("simulate --scenario " + (dir / "empty.toml").string() + " --out " + (dir / "o").string(), dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("empty.toml"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "o" / "truth.csv"));
}

}  // namespace
}  // namespace imfphd
