#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "imfphd/core/error.hpp"
#include "imfphd/io/scenario_toml.hpp"

namespace imfphd {
namespace {

const std::filesystem::path kDataDir = IMFPHD_TEST_DATA_DIR;

std::filesystem::path source_dir() {
#ifdef IMFPHD_SOURCE_DIR
  return IMFPHD_SOURCE_DIR;
#else
  return kDataDir.parent_path().parent_path();
#endif
}

// Exact equality of matrices, including their shapes.
::testing::AssertionResult same(const Matrix& a, const Matrix& b, const std::string& what) {
  if (a.rows() != b.rows() || a.cols() != b.cols())
    return ::testing::AssertionFailure()
           << what << ": shape " << a.rows() << "x" << a.cols() << " vs " << b.rows() << "x" << b.cols();
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    for (Eigen::Index j = 0; j < a.cols(); ++j)
      if (a(i, j) != b(i, j))
        return ::testing::AssertionFailure()
               << what << "(" << i << "," << j << "): " << a(i, j) << " vs " << b(i, j);
  return ::testing::AssertionSuccess();
}

void expect_same_gaussians(const std::vector<WeightedGaussian>& a, const std::vector<WeightedGaussian>& b,
                           const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].weight, b[i].weight) << what << " " << i;
    EXPECT_TRUE(same(a[i].mean, b[i].mean, what + " mean"));
    EXPECT_TRUE(same(a[i].covariance, b[i].covariance, what + " covariance"));
  }
}

// Every field of the scenario, exactly.
void expect_same_scenario(const Scenario& a, const Scenario& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.scans, b.scans);
  ASSERT_EQ(a.targets.size(), b.targets.size());
  for (std::size_t i = 0; i < a.targets.size(); ++i) {
    EXPECT_EQ(a.targets[i].id, b.targets[i].id);
    EXPECT_EQ(a.targets[i].born, b.targets[i].born);
    EXPECT_EQ(a.targets[i].dies, b.targets[i].dies);
    EXPECT_TRUE(same(a.targets[i].initial_state, b.targets[i].initial_state, "x0"));
  }
  const TrackingModel& m = a.model;
  const TrackingModel& n = b.model;
  EXPECT_TRUE(same(m.motion.F, n.motion.F, "F"));
  EXPECT_TRUE(same(m.motion.Q, n.motion.Q, "Q"));
  EXPECT_EQ(m.motion.p_S, n.motion.p_S);
  ASSERT_EQ(m.spawns.size(), n.spawns.size());
  for (std::size_t i = 0; i < m.spawns.size(); ++i) {
    EXPECT_EQ(m.spawns[i].w, n.spawns[i].w);
    EXPECT_TRUE(same(m.spawns[i].F, n.spawns[i].F, "spawn F"));
    EXPECT_TRUE(same(m.spawns[i].d, n.spawns[i].d, "spawn d"));
    EXPECT_TRUE(same(m.spawns[i].Q, n.spawns[i].Q, "spawn Q"));
  }
  expect_same_gaussians(m.birth.components, n.birth.components, "birth");
  EXPECT_TRUE(same(m.measurement.H, n.measurement.H, "H"));
  EXPECT_EQ(m.measurement.p_D, n.measurement.p_D);
  expect_same_gaussians(m.measurement.noise.components, n.measurement.noise.components, "noise");
  EXPECT_EQ(m.clutter.rate, n.clutter.rate);
  ASSERT_EQ(m.clutter.region.boxes.size(), n.clutter.region.boxes.size());
  for (std::size_t i = 0; i < m.clutter.region.boxes.size(); ++i) {
    EXPECT_TRUE(same(m.clutter.region.boxes[i].lower, n.clutter.region.boxes[i].lower, "lower"));
    EXPECT_TRUE(same(m.clutter.region.boxes[i].upper, n.clutter.region.boxes[i].upper, "upper"));
  }
  EXPECT_EQ(m.reduction.prune_threshold, n.reduction.prune_threshold);
  EXPECT_EQ(m.reduction.merge_threshold, n.reduction.merge_threshold);
  EXPECT_EQ(m.reduction.max_components, n.reduction.max_components);
  EXPECT_EQ(m.gating.enabled, n.gating.enabled);
  EXPECT_EQ(m.gating.probability, n.gating.probability);
  EXPECT_EQ(m.extraction.weight_threshold, n.extraction.weight_threshold);
  ASSERT_EQ(m.imf.transition.has_value(), n.imf.transition.has_value());
  if (m.imf.transition) {
    EXPECT_TRUE(same(*m.imf.transition, *n.imf.transition, "transition"));
  }
  EXPECT_EQ(m.smc.particles_per_target, n.smc.particles_per_target);
  EXPECT_EQ(m.smc.birth_particles_per_component, n.smc.birth_particles_per_component);
  EXPECT_EQ(m.smc.max_particles, n.smc.max_particles);
  EXPECT_EQ(m.smc.seed, n.smc.seed);
  EXPECT_EQ(a.noise_fit.oracle, b.noise_fit.oracle);
  EXPECT_EQ(a.noise_fit.samples, b.noise_fit.samples);
  EXPECT_EQ(a.noise_fit.components, b.noise_fit.components);
  EXPECT_EQ(a.noise_fit.max_components, b.noise_fit.max_components);
  EXPECT_EQ(a.noise_fit.zero_mean, b.noise_fit.zero_mean);
  EXPECT_EQ(a.noise_fit.seed, b.noise_fit.seed);
}

// A small valid document; error tests edit one piece of it.
const std::string kBase = R"(name = "test"
scans = 50

[motion]
F = [[1.0, 1.0, 0.0, 0.0],
     [0.0, 1.0, 0.0, 0.0],
     [0.0, 0.0, 1.0, 1.0],
     [0.0, 0.0, 0.0, 1.0]]
Q_diag = [0.01, 0.1, 0.01, 0.1]
p_S = 0.99

[[birth]]
w = 0.03
m = [20.0, 0.0, 20.0, 0.0]
P_diag = [100.0, 100.0, 100.0, 100.0]

[measurement]
H = [[1.0, 0.0, 0.0, 0.0],
     [0.0, 0.0, 1.0, 0.0]]
p_D = 0.98

[[noise]]
w = 0.7
mu = [0.0, 0.0]
R = [[0.01, 0.0], [0.0, 0.01]]

[[noise]]
w = 0.3
mu = [0.0, 0.0]
R_diag = [100.0, 100.0]

[clutter]
rate = 10
region = { lower = [0, 0], upper = [200, 200] }

[[target]]
id = 1
born = 1
dies = 40
x0 = [20.0, 1.5, 20.0, 1.0]

[[target]]
id = 2
born = 5
dies = 50
x0 = [180.0, -1.0, 30.0, 1.4]
)";

std::string edit(const std::string& from, const std::string& to) {
  const auto at = kBase.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  EXPECT_EQ(kBase.find(from, at + 1), std::string::npos) << "not unique: " << from;
  std::string out = kBase;
  return out.replace(at, from.size(), to);
}

struct Position {
  std::size_t line;
  std::size_t column;
};

// 1-based line and column of `needle` (which must occur once) plus `offset` characters.
Position position_of(const std::string& text, const std::string& needle, std::size_t offset = 0) {
  const auto at = text.find(needle);
  EXPECT_NE(at, std::string::npos) << needle;
  EXPECT_EQ(text.find(needle, at + 1), std::string::npos) << "not unique: " << needle;
  const std::size_t index = at + offset;
  const auto line_start = text.rfind('\n', index == 0 ? 0 : index - 1);
  const std::size_t line = 1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + index, '\n'));
  const std::size_t column = line_start == std::string::npos || index == 0 ? index + 1 : index - line_start;
  return {line, column};
}

// Parsing `text` fails at `where` with a message containing each of `words`.
void expect_error(const std::string& text, Position where, std::initializer_list<std::string> words) {
  try {
    parse_scenario_toml(text, "case.toml");
    ADD_FAILURE() << "no ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.where().file, "case.toml");
    EXPECT_EQ(e.where().line, where.line) << e.what();
    EXPECT_EQ(e.where().column, where.column) << e.what();
    for (const auto& word : words)
      EXPECT_NE(e.message().find(word), std::string::npos) << word << " in " << e.what();
  }
}

// The error is at `needle` + `offset` in the edited text.
void expect_error_at(const std::string& text, const std::string& needle, std::size_t offset,
                     std::initializer_list<std::string> words) {
  expect_error(text, position_of(text, needle, offset), words);
}

TEST(ScenarioToml, PositionHelperCountsFromOne) {
  const Position p = position_of("ab\ncd = 1\n", "= 1", 2);
  EXPECT_EQ(p.line, 2u);
  EXPECT_EQ(p.column, 6u);
  const Position q = position_of("xyz", "x");
  EXPECT_EQ(q.line, 1u);
  EXPECT_EQ(q.column, 1u);
}

TEST(ScenarioToml, BaseDocumentParsesWithDefaultsForOmittedSections) {
  const Scenario s = parse_scenario_toml(kBase, "base.toml");
  EXPECT_EQ(s.name, "test");
  EXPECT_EQ(s.scans, 50);
  EXPECT_EQ(s.model.motion.F(0, 1), 1.0);
  EXPECT_EQ(s.model.motion.Q(1, 1), 0.1);
  EXPECT_EQ(s.model.motion.Q(0, 1), 0.0);
  EXPECT_EQ(s.model.measurement.H(1, 2), 1.0);
  ASSERT_EQ(s.model.measurement.noise.size(), 2u);
  EXPECT_EQ(s.model.measurement.noise.components[1].covariance(1, 1), 100.0);
  EXPECT_EQ(s.model.clutter.rate, 10.0);
  ASSERT_EQ(s.model.clutter.region.boxes.size(), 1u);
  EXPECT_EQ(s.model.clutter.region.boxes[0].upper[1], 200.0);
  ASSERT_EQ(s.targets.size(), 2u);
  EXPECT_EQ(s.targets[1].born, 5);
  EXPECT_EQ(s.targets[1].initial_state[1], -1.0);
  // Omitted sections keep the struct defaults.
  const TrackingModel defaults;
  EXPECT_EQ(s.model.reduction.max_components, defaults.reduction.max_components);
  EXPECT_EQ(s.model.gating.probability, defaults.gating.probability);
  EXPECT_FALSE(s.model.imf.transition.has_value());
  EXPECT_EQ(s.model.smc.particles_per_target, defaults.smc.particles_per_target);
  EXPECT_EQ(s.noise_fit.max_components, NoiseFitConfig{}.max_components);
  EXPECT_FALSE(s.noise_fit.components.has_value());
  EXPECT_TRUE(s.model.spawns.empty());
}

TEST(ScenarioToml, FullScenarioWithThreeNoiseComponentsTwoBoxesSpawnsAndTransitionParses) {
  const Scenario s = read_scenario_toml(kDataDir / "scenarios" / "three_noise_components.toml");
  EXPECT_EQ(s.name, "three-components");
  EXPECT_EQ(s.scans, 60);
  EXPECT_EQ(s.model.motion.p_S, 0.95);
  EXPECT_EQ(s.model.motion.Q(0, 1), 0.02);
  ASSERT_EQ(s.model.spawns.size(), 2u);
  EXPECT_EQ(s.model.spawns[0].w, 0.05);
  EXPECT_EQ(s.model.spawns[0].d[3], -1.0);
  EXPECT_EQ(s.model.spawns[1].F(1, 1), 0.5);
  EXPECT_EQ(s.model.spawns[1].Q(1, 1), 0.0);
  ASSERT_EQ(s.model.birth.components.size(), 2u);
  EXPECT_EQ(s.model.birth.components[0].covariance(0, 1), 1.0);
  EXPECT_EQ(s.model.birth.components[1].mean[0], 350.0);
  EXPECT_EQ(s.model.measurement.p_D, 0.9);
  ASSERT_EQ(s.model.measurement.noise.size(), 3u);
  EXPECT_EQ(s.model.measurement.noise.components[1].mean[1], -1.0);
  EXPECT_EQ(s.model.measurement.noise.components[1].covariance(0, 1), 1.0);
  EXPECT_EQ(s.model.measurement.noise.components[2].weight, 0.1);
  EXPECT_EQ(s.model.clutter.rate, 12.5);
  ASSERT_EQ(s.model.clutter.region.boxes.size(), 2u);
  EXPECT_EQ(s.model.clutter.region.boxes[1].lower[0], 200.0);
  EXPECT_EQ(s.model.clutter.region.volume(), 40000.0);
  ASSERT_EQ(s.targets.size(), 2u);
  EXPECT_EQ(s.targets[0].id, 7);
  EXPECT_EQ(s.targets[1].dies, 45);
  EXPECT_EQ(s.model.reduction.prune_threshold, 1e-4);
  EXPECT_EQ(s.model.reduction.merge_threshold, 2.5);
  EXPECT_EQ(s.model.reduction.max_components, 50u);
  EXPECT_FALSE(s.model.gating.enabled);
  EXPECT_EQ(s.model.gating.probability, 0.99);
  EXPECT_EQ(s.model.extraction.weight_threshold, 0.4);
  ASSERT_TRUE(s.model.imf.transition.has_value());
  EXPECT_EQ(s.model.imf.transition->rows(), 3);
  EXPECT_EQ((*s.model.imf.transition)(2, 2), 0.4);
  EXPECT_EQ(s.model.smc.particles_per_target, 2000u);
  EXPECT_EQ(s.model.smc.birth_particles_per_component, 1000u);
  EXPECT_EQ(s.model.smc.max_particles, 100000u);
  EXPECT_EQ(s.model.smc.seed, 42u);
  EXPECT_TRUE(s.noise_fit.oracle);
  EXPECT_EQ(s.noise_fit.samples, 5000u);
  EXPECT_EQ(s.noise_fit.components, std::optional<std::size_t>(3));
  EXPECT_EQ(s.noise_fit.max_components, 5u);
  EXPECT_TRUE(s.noise_fit.zero_mean);
  EXPECT_EQ(s.noise_fit.seed, UINT64_MAX);
}

TEST(ScenarioToml, WrittenFullScenarioParsesBackEqual) {
  const Scenario s = read_scenario_toml(kDataDir / "scenarios" / "three_noise_components.toml");
  const std::string text = scenario_to_toml(s);
  const Scenario back = parse_scenario_toml(text, "written.toml");
  expect_same_scenario(s, back);
  // Writing is a fixed point: the second writing is the first.
  EXPECT_EQ(scenario_to_toml(back), text);
}

TEST(ScenarioToml, RoundTripKeepsAwkwardDoublesExactly) {
  Scenario s = parse_scenario_toml(kBase, "base.toml");
  s.name = "quote \" backslash \\ tab \t end";
  s.model.motion.p_S = 1.0 / 3.0;
  s.model.motion.Q(0, 1) = s.model.motion.Q(1, 0) = 1e-300;  // not diagonal: written in full
  s.model.motion.F(0, 1) = std::numbers::pi;
  s.model.measurement.p_D = 0.1 + 0.2;
  s.model.measurement.noise.components[0].weight = 0.7000000000000001;
  s.model.measurement.noise.components[1].weight = 1.0 - 0.7000000000000001;
  s.model.measurement.noise.components[0].mean[0] = -2.5e17;
  s.model.birth.components[0].mean[1] = 123456789012345680.0;
  s.model.birth.components[0].weight = 5e-324;  // the smallest subnormal
  s.targets[0].initial_state[3] = -0.0;
  s.model.clutter.rate = 987654.3210987654;  // within ScenarioFileLimits::kClutterRate
  s.model.reduction.prune_threshold = 1e-5;
  s.model.smc.seed = 9223372036854775807u;  // largest TOML integer
  s.noise_fit.seed = 9223372036854775808u;  // one more: written as a string
  s.noise_fit.components = 2;
  s.noise_fit.oracle = true;  // a transition names the given noise components
  s.model.imf.transition = Matrix{{0.9, 0.1}, {0.25, 0.75}};
  const Scenario back = parse_scenario_toml(scenario_to_toml(s), "written.toml");
  expect_same_scenario(s, back);
  EXPECT_TRUE(std::signbit(back.targets[0].initial_state[3]));
}

TEST(ScenarioToml, EmptyBirthAndTargetListsRoundTrip) {
  Scenario s = parse_scenario_toml(kBase, "base.toml");
  s.model.birth.components.clear();
  s.targets.clear();
  const std::string text = scenario_to_toml(s);
  expect_same_scenario(s, parse_scenario_toml(text, "written.toml"));
}

TEST(ScenarioToml, PaperScenarioRoundTrips) {
  const Scenario paper = paper_scenario();
  expect_same_scenario(paper, parse_scenario_toml(scenario_to_toml(paper), "paper.toml"));
}

TEST(ScenarioToml, ShippedPaperFileEqualsEmbeddedPaperScenario) {
  const Scenario from_file = read_scenario_toml(source_dir() / "scenarios" / "paper.toml");
  expect_same_scenario(paper_scenario(), from_file);
}

TEST(ScenarioToml, EveryEmbeddedScenarioRoundTripsAndIsShipped) {
  for (const std::string& name : embedded_scenario_names()) {
    const Scenario s = embedded_scenario(name);
    EXPECT_EQ(s.name, name);
    expect_same_scenario(s, parse_scenario_toml(scenario_to_toml(s), name + ".toml"));
    expect_same_scenario(s, read_scenario_toml(source_dir() / "scenarios" / (name + ".toml")));
  }
  EXPECT_THROW(embedded_scenario("no-such-world"), InvalidArgument);
}

TEST(ScenarioToml, MissingFileIsParseErrorNamingTheFile) {
  const auto path = kDataDir / "scenarios" / "no_such_file.toml";
  try {
    read_scenario_toml(path);
    ADD_FAILURE() << "no ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.where().file, path.string());
    EXPECT_NE(std::string(e.what()).find("no_such_file.toml"), std::string::npos);
  }
}

TEST(ScenarioToml, SyntaxErrorReportsTomlPosition) {
  const std::string text = edit("mu = [0.0, 0.0]\nR_diag", "mu = [0.0,, 0.0]\nR_diag");
  expect_error_at(text, ",, 0.0]", 1, {"comma"});
  const std::string duplicate = edit("p_S = 0.99", "p_S = 0.99\np_S = 0.9");
  expect_error_at(duplicate, "p_S = 0.9\n", 6, {"p_S"});
}

// A key defined twice is named as written, quoted or bare, also inside an inline table (toml++ 3.3
// itself garbled a quoted key: '"rate"' came out as '"rarate" ').
TEST(ScenarioToml, ARedefinedKeyIsNamedAsWritten) {
  const std::string quoted = edit("rate = 10", "rate = 10\n\"rate\" = 5.0");
  expect_error_at(quoted, "\"rate\" = 5.0", 9, {"cannot redefine existing integer \"rate\""});
  const std::string single = edit("rate = 10", "rate = 10\n'rate' = 5");
  expect_error_at(single, "'rate' = 5", 9, {"cannot redefine existing integer 'rate'"});
  const std::string bare = edit("rate = 10", "rate = 10\nrate = 5");
  expect_error_at(bare, "rate = 5", 7, {"cannot redefine existing integer 'rate'"});
  const std::string inline_table = edit("rate = 10", "rate = 10\nx = { 'on' = true, 'on' = false }");
  expect_error_at(inline_table, "false }", 0, {"cannot redefine existing boolean 'on'"});
}

TEST(ScenarioToml, UnknownKeysAreNamedWithTheirTable) {
  expect_error_at(edit("scans = 50", "scans = 50\ncolour = \"red\""), "colour", 0, {"'colour'", "top level"});
  expect_error_at(edit("p_S = 0.99", "p_S = 0.99\np_s = 0.9"), "p_s", 0, {"'p_s'", "motion"});
  expect_error_at(edit("id = 2", "id = 2\nspeed = 3"), "speed", 0, {"'speed'", "target[2]"});
  expect_error_at(edit("upper = [200, 200] }", "upper = [200, 200], extra = 1 }"), "extra", 0,
                  {"'extra'", "clutter.region"});
  expect_error_at(kBase + "[smc]\nparticles = 10\n", "particles =", 0, {"'particles'", "smc"});
}

TEST(ScenarioToml, WrongTypesAreRejected) {
  expect_error_at(edit("rate = 10", "rate = \"10\""), "\"10\"", 0, {"clutter.rate", "a number", "a string"});
  expect_error_at(edit("scans = 50", "scans = 50.0"), "50.0", 0, {"scans", "an integer", "a float"});
  expect_error_at(edit("id = 2", "id = 2.0"), "2.0\n", 0, {"target[2].id", "an integer"});
  expect_error_at(edit("name = \"test\"", "name = 3"), "name = 3", 7, {"name", "a string"});
  expect_error_at(kBase + "[gating]\nenabled = 1\n", "enabled = 1", 10, {"gating.enabled", "a boolean"});
  expect_error_at(edit("x0 = [20.0, 1.5, 20.0, 1.0]", "x0 = [20.0, 1.5, \"a\", 1.0]"), "\"a\"", 0,
                  {"target[1].x0[3]", "a number"});
  expect_error_at(edit("region = { lower = [0, 0], upper = [200, 200] }", "region = 5"), "region = 5", 9,
                  {"clutter.region", "array of tables"});
  expect_error_at(edit("F = [[1.0, 1.0, 0.0, 0.0],\n", "F = [5, [1.0, 1.0, 0.0, 0.0],\n"), "5, [1.0", 0,
                  {"motion.F row 1", "array of numbers"});
}

TEST(ScenarioToml, NegativeAndOversizedCountsAreRejected) {
  expect_error_at(kBase + "[reduction]\nmax_components = -3\n", "-3", 0,
                  {"reduction.max_components", ">= 1"});
  expect_error_at(kBase + "[smc]\nbirth_particles_per_component = -1\n", "-1\n", 0,
                  {"smc.birth_particles_per_component", "0..1000000"});
  expect_error_at(kBase + "[noise_fit]\nseed = -5\n", "-5", 0, {"noise_fit.seed"});
  expect_error_at(kBase + "[noise_fit]\nseed = \"18446744073709551616\"\n", "\"1844", 0, {"noise_fit.seed"});
  expect_error_at(edit("scans = 50", "scans = 0"), "scans = 0", 8, {"scans", "1..1000000"});
  expect_error_at(edit("scans = 50", "scans = 5000000000"), "5000000000", 0, {"scans"});
  expect_error_at(edit("id = 2", "id = -2"), "-2", 0, {"target[2].id"});
}

// Counts that would fail for want of memory (std::bad_alloc, with no place named) or run for hours
// are errors at their own line and column. Each limit itself is accepted.
TEST(ScenarioToml, CountsBeyondTheFileLimitsAreRejectedWhereTheyStand) {
  using Limits = ScenarioFileLimits;
  expect_error_at(edit("scans = 50", "scans = 1000001"), "1000001", 0, {"scans", "1..1000000"});
  expect_error_at(edit("rate = 10", "rate = 1e12"), "1e12", 0, {"clutter.rate", "at most 1000000"});
  expect_error_at(kBase + "[noise_fit]\nsamples = 100000000000\n", "100000000000", 0,
                  {"noise_fit.samples", "1..10000000"});
  expect_error_at(kBase + "[noise_fit]\nmax_components = 100000\n", "100000", 0,
                  {"noise_fit.max_components", "1..64"});
  expect_error_at(kBase + "[noise_fit]\ncomponents = 65\n", "65", 0, {"noise_fit.components", "1..64"});
  expect_error_at(kBase + "[smc]\nparticles_per_target = 1000000000000\n", "1000000000000", 0,
                  {"smc.particles_per_target", "1..1000000"});
  expect_error_at(kBase + "[smc]\nbirth_particles_per_component = 1000001\n", "1000001", 0,
                  {"smc.birth_particles_per_component", "0..1000000"});
  expect_error_at(kBase + "[smc]\nmax_particles = 10000001\n", "10000001", 0,
                  {"smc.max_particles", "1..10000000"});

  const Scenario at_limits = parse_scenario_toml(
      edit("scans = 50", "scans = 1000000") + "[noise_fit]\nsamples = 10000000\nmax_components = 64\n" +
          "[smc]\nparticles_per_target = 1000000\nbirth_particles_per_component = 1000000\n" +
          "max_particles = 10000000\n",
      "limits.toml");
  EXPECT_EQ(at_limits.scans, Limits::kScans);
  EXPECT_EQ(at_limits.noise_fit.samples, static_cast<std::size_t>(Limits::kNoiseSamples));
  EXPECT_EQ(at_limits.noise_fit.max_components, static_cast<std::size_t>(Limits::kNoiseComponents));
  EXPECT_EQ(at_limits.model.smc.particles_per_target, static_cast<std::size_t>(Limits::kParticlesPerTarget));
  EXPECT_EQ(at_limits.model.smc.birth_particles_per_component,
            static_cast<std::size_t>(Limits::kBirthParticles));
  EXPECT_EQ(at_limits.model.smc.max_particles, static_cast<std::size_t>(Limits::kParticles));
  EXPECT_EQ(parse_scenario_toml(edit("rate = 10", "rate = 1e6"), "rate.toml").model.clutter.rate, 1e6);
}

TEST(ScenarioToml, ProbabilitiesOutsideTheirRangeAreRejected) {
  expect_error_at(edit("p_S = 0.99", "p_S = 1.5"), "p_S = 1.5", 6, {"motion.p_S", "[0, 1]"});
  expect_error_at(edit("p_D = 0.98", "p_D = -0.1"), "-0.1", 0, {"measurement.p_D"});
  expect_error_at(kBase + "[gating]\nprobability = 1.0\n", "1.0\n", 0, {"gating.probability", "(0, 1)"});
  expect_error_at(kBase + "[gating]\nprobability = 0\n", "probability = 0", 14, {"gating.probability"});
  expect_error_at(edit("w = 0.7", "w = 1.2"), "1.2", 0, {"noise[1].w"});
}

TEST(ScenarioToml, NoiseWeightsMustSumToOne) {
  const std::string text = edit("w = 0.3", "w = 0.2");
  // Reported at the first [[noise]] header's key.
  expect_error(text, position_of(text, "[[noise]]\nw = 0.7", 2), {"noise weights", "sum to 1"});
  // Within the tolerance is fine.
  EXPECT_NO_THROW(parse_scenario_toml(edit("w = 0.3", "w = 0.3000000001"), "ok.toml"));
}

TEST(ScenarioToml, CovariancesMustBePositiveDefiniteAndOfTheRightSize) {
  expect_error_at(edit("P_diag = [100.0, 100.0, 100.0, 100.0]", "P_diag = [100.0, -1.0, 100.0, 100.0]"),
                  "[100.0, -1.0", 0, {"birth[1].P_diag", "positive definite"});
  expect_error_at(edit("R = [[0.01, 0.0], [0.0, 0.01]]", "R = [[0.01, 0.5], [0.0, 0.01]]"), "[[0.01, 0.5]", 0,
                  {"noise[1].R", "symmetric positive definite"});
  expect_error_at(edit("R = [[0.01, 0.0], [0.0, 0.01]]", "R = [[1.0, 2.0], [2.0, 1.0]]"), "[[1.0, 2.0]", 0,
                  {"noise[1].R"});
  // Process noise may be singular, but not indefinite.
  EXPECT_NO_THROW(
      parse_scenario_toml(edit("Q_diag = [0.01, 0.1, 0.01, 0.1]", "Q_diag = [0.0, 0.1, 0.0, 0.1]"), "ok"));
  expect_error_at(edit("Q_diag = [0.01, 0.1, 0.01, 0.1]", "Q_diag = [0.01, -0.1, 0.01, 0.1]"), "[0.01, -0.1",
                  0, {"motion.Q_diag", "semi-definite"});
  expect_error_at(edit("R_diag = [100.0, 100.0]", "R_diag = [100.0, 100.0, 1.0]"), "[100.0, 100.0, 1.0]", 0,
                  {"noise[2].R_diag", "3 entries", "expected 2"});
  expect_error_at(edit("R = [[0.01, 0.0], [0.0, 0.01]]", "R = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0]]"),
                  "[[0.01, 0.0, 0.0]", 0, {"noise[1].R", "2x2", "2x3"});
  expect_error_at(edit("R_diag = [100.0, 100.0]", "R_diag = [100.0, 100.0]\nR = [[1.0, 0.0], [0.0, 1.0]]"),
                  "R_diag", 0, {"noise[2]", "both"});
  const std::string missing = edit("P_diag = [100.0, 100.0, 100.0, 100.0]\n", "");
  expect_error_at(missing, "[[birth]]", 0, {"birth[1]", "'P'"});
}

TEST(ScenarioToml, MatrixRowsMustHaveEqualLength) {
  expect_error_at(edit("     [0.0, 0.0, 1.0, 0.0]]", "     [0.0, 0.0, 1.0]]"), "[0.0, 0.0, 1.0]]", 0,
                  {"measurement.H row 2", "3 entries", "row 1 has 4"});
}

TEST(ScenarioToml, DimensionsMustAgreeWithMotionAndMeasurement) {
  expect_error_at(edit("m = [20.0, 0.0, 20.0, 0.0]", "m = [20.0, 0.0, 20.0]"), "[20.0, 0.0, 20.0]", 0,
                  {"birth[1].m", "3 entries", "expected 4", "state dimension"});
  expect_error_at(edit("x0 = [180.0, -1.0, 30.0, 1.4]", "x0 = [180.0, -1.0, 30.0, 1.4, 0.0]"), "[180.0", 0,
                  {"target[2].x0", "expected 4"});
  expect_error_at(edit("H = [[1.0, 0.0, 0.0, 0.0],\n     [0.0, 0.0, 1.0, 0.0]]",
                       "H = [[1.0, 0.0, 0.0],\n [0.0, 1.0, 0.0]]"),
                  "[[1.0, 0.0, 0.0]", 0, {"measurement.H", "?x4", "2x3"});
  expect_error_at(edit("w = 0.3\nmu = [0.0, 0.0]", "w = 0.3\nmu = [0.0, 0.0, 0.0]"), "[0.0, 0.0, 0.0]", 0,
                  {"noise[2].mu", "measurement dimension"});
  expect_error_at(edit("lower = [0, 0]", "lower = [0, 0, 0]"), "[0, 0, 0]", 0, {"clutter.region.lower"});
  expect_error_at(edit("Q_diag = [0.01, 0.1, 0.01, 0.1]", "Q_diag = [0.01, 0.1, 0.01]"), "[0.01, 0.1, 0.01]",
                  0, {"motion.Q_diag"});
  expect_error_at(edit("F = [[1.0, 1.0, 0.0, 0.0],\n", "F = [[1.0, 1.0, 0.0, 0.0, 0.0],\n"),
                  "[0.0, 1.0, 0.0, 0.0]", 0, {"motion.F row 2", "4 entries", "row 1 has 5"});
}

TEST(ScenarioToml, TargetLifetimesMustLieInsideTheScans) {
  expect_error_at(edit("dies = 50", "dies = 3"), "dies = 3", 7, {"target[2].dies", "5..50"});
  expect_error_at(edit("born = 5", "born = 51"), "51", 0, {"target[2].born", "1..50"});
  expect_error_at(edit("born = 1", "born = 0"), "born = 0", 7, {"target[1].born"});
  expect_error_at(edit("dies = 50", "dies = 51"), "51", 0, {"target[2].dies"});
  expect_error_at(edit("id = 2", "id = 1"), "id = 1\nborn = 5", 5, {"target[2].id", "already used"});
}

TEST(ScenarioToml, MissingRequiredPartsAreNamed) {
  expect_error_at(edit("Q_diag = [0.01, 0.1, 0.01, 0.1]\n", ""), "[motion]", 0, {"motion", "'Q'"});
  const std::string no_targets = kBase.substr(0, kBase.find("[[target]]"));
  try {
    parse_scenario_toml(no_targets, "case.toml");
    ADD_FAILURE() << "no ParseError";
  } catch (const ParseError& e) {
    EXPECT_NE(e.message().find("'target'"), std::string::npos) << e.what();
  }
}

// The library takes any dimensions; a reader that needs some (the command line's CSV files: a
// 4-state and 2-D measurements) is told at measurement.H or motion.F.
TEST(ScenarioToml, AShapeAskedForIsCheckedAtTheMatrixThatSetsIt) {
  EXPECT_NO_THROW(parse_scenario_toml(kBase, "case.toml", ScenarioShape::csv_files()));
  const auto fails_at = [](const ScenarioShape& shape, const std::string& needle,
                           std::initializer_list<std::string> words) {
    try {
      parse_scenario_toml(kBase, "case.toml", shape);
      ADD_FAILURE() << "no ParseError";
    } catch (const ParseError& e) {
      const Position where = position_of(kBase, needle);
      EXPECT_EQ(e.where().line, where.line) << e.what();
      EXPECT_EQ(e.where().column, where.column) << e.what();
      for (const auto& word : words) EXPECT_NE(e.message().find(word), std::string::npos) << e.what();
    }
  };
  fails_at({4, 3, "the reader"}, "[[1.0, 0.0, 0.0, 0.0],\n     [0.0, 0.0, 1.0",
           {"measurement.H has 2 rows", "the reader needs measurements of dimension 3"});
  fails_at({6, 2, "the reader"}, "[[1.0, 1.0, 0.0, 0.0]", {"motion.F is 4x4", "a state of dimension 6"});
}

TEST(ScenarioToml, RegionsAndTransitionsAreChecked) {
  expect_error_at(edit("upper = [200, 200]", "upper = [200, 0]"), "[200, 0]", 0,
                  {"clutter.region.upper", "exceed"});
  const std::string two_boxes = edit("region = { lower = [0, 0], upper = [200, 200] }",
                                     "region = [{ lower = [0, 0], upper = [200, 200] },\n"
                                     "          { lower = [100, 0], upper = [300, 200] }]");
  expect_error_at(two_boxes, "{ lower = [100", 0, {"clutter.region[2]", "overlaps clutter.region[1]"});
  expect_error_at(kBase + "[imf]\ntransition = [[0.9, 0.2], [0.5, 0.5]]\n", "[0.9, 0.2]", 0,
                  {"imf.transition row 1", "sum to 1"});
  expect_error_at(kBase + "[imf]\ntransition = [[1.1, -0.1], [0.5, 0.5]]\n", "-0.1", 0,
                  {"imf.transition[1][2]"});
  expect_error_at(kBase + "[imf]\ntransition = [[1.0]]\n", "[[1.0]]", 0,
                  {"imf.transition", "2x2", "[[noise]]"});
  expect_error_at(kBase + "[reduction]\nmerge_threshold = -4\n", "-4", 0, {"reduction.merge_threshold"});
  // A valid transition, but for a fitted mixture (oracle = false, the default) it names nothing.
  const std::string sticky = "[imf]\ntransition = [[0.9, 0.1], [0.3, 0.7]]\n";
  expect_error_at(kBase + sticky, "[[0.9, 0.1]", 0, {"imf.transition", "oracle = true"});
  EXPECT_NO_THROW(parse_scenario_toml(kBase + sticky + "[noise_fit]\noracle = true\n", "case.toml"));
  // A fixed L of the fit needs L (nz + 1) samples.
  expect_error_at(kBase + "[noise_fit]\nsamples = 8\ncomponents = 3\n", "components = 3", 13,
                  {"noise_fit.components", "at least 9 samples", "samples = 8"});
  EXPECT_NO_THROW(parse_scenario_toml(kBase + "[noise_fit]\nsamples = 9\ncomponents = 3\n", "case.toml"));
  // Regression: under BIC, samples below nz + 1 failed only in the fit, with no file or position.
  expect_error_at(kBase + "[noise_fit]\nsamples = 2\n", "samples = 2", 10,
                  {"noise_fit.samples = 2", "nz + 1 = 3"});
  EXPECT_NO_THROW(parse_scenario_toml(kBase + "[noise_fit]\nsamples = 3\n", "case.toml"));
  EXPECT_NO_THROW(parse_scenario_toml(kBase + "[noise_fit]\noracle = true\nsamples = 1\n", "case.toml"));
}

// Regression (found by fuzz_scenario_toml): toml++ 3.3 reaches an unreachable branch on some
// non-ASCII characters where whitespace may stand; the reader rejects them first, with position,
// and still accepts non-ASCII text inside strings and comments.
TEST(ScenarioToml, NonAsciiOutsideStringsIsAPositionedError) {
  try {
    (void)parse_scenario_toml("name = \xc5\x84\n", "x.toml");
    FAIL() << "accepted";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.where().line, 1u);
    EXPECT_EQ(e.where().column, 8u);
  }
  std::string text = scenario_to_toml(paper_scenario());
  text.replace(text.find("name = \"paper\""), 14, "name = \"p\xc3\xa4per\" # \xc3\xa9t\xc3\xa9");
  EXPECT_EQ(parse_scenario_toml(text, "ok.toml").name, "p\xc3\xa4per");
}

// A quote inside a bare token opens no string for toml++, which reads on through the token; the
// non-ASCII after it is rejected like any other outside a string (the kept fuzz input
// toml_unreachable_non_ascii_after_quote_in_token). Quoted keys and array items still open strings.
TEST(ScenarioToml, QuoteInsideATokenOpensNoString) {
  struct Case {
    std::string text;
    std::size_t column;
  };
  // After a value's point too (the kept fuzz input toml_unreachable_quote_after_a_values_point):
  // there a '.' separates no key parts.
  for (const Case& c : {Case{"se=0xTargetx\"\xEF\xBB\xB7\n", 14}, Case{"a = 0xZ\"\xC3\xA9\"\n", 9},
                        Case{"a = 0.'\"\xEF\xBB\xBB\n", 9}, Case{"a = [1, 0.'\xC3\xA9']\n", 12}}) {
    try {
      (void)parse_scenario_toml(c.text, "q.toml");
      ADD_FAILURE() << "accepted: " << c.text;
    } catch (const ParseError& e) {
      EXPECT_NE(std::string(e.what()).find("non-ASCII"), std::string::npos) << e.what();
      EXPECT_EQ(e.where().line, 1u) << e.what();
      EXPECT_EQ(e.where().column, c.column) << e.what();
    }
  }
  std::string text = scenario_to_toml(paper_scenario());
  text.replace(text.find("name = \"paper\""), 14, "\"name\" = \"p\xc3\xa4per\"");
  text +=
      "\n[extra]\nlist = [ \"\xc3\xa9\", '\xc3\xbc' ]\ninline = { \"k\xc3\xa9\" = \"\xc3\xa9\", a.'\xc3\xa9' "
      "= 1 }\n"
      "[extra.'\xc3\xa9']\nk.\"\xc3\xbc\" = 2\n";
  try {
    EXPECT_EQ(parse_scenario_toml(text, "ok.toml").name, "p\xc3\xa4per");
  } catch (const ParseError& e) {
    // An unknown table may be refused, but not for its non-ASCII strings.
    EXPECT_EQ(std::string(e.what()).find("non-ASCII"), std::string::npos) << e.what();
  }
}

// In a multi-line basic string toml++ 3.3 asks whether the character after a backslash, and the
// first after a line-ending backslash's line breaks, is whitespace, and reaches the same
// unreachable branch on some non-ASCII ones (the kept fuzz input
// toml_unreachable_multi_line_escape_non_ascii). Both are positioned errors; a \u escape there,
// and non-ASCII text elsewhere in the string, still read.
TEST(ScenarioToml, NonAsciiAfterABackslashInAMultiLineStringIsAPositionedError) {
  struct Case {
    std::string text;
    std::size_t line, column;
  };
  for (const Case& c :
       {Case{"name = \"\"\"a\\\xc3\xa9\"\"\"\n", 1, 13}, Case{"name = \"\"\"a\\\n  \xc3\xa9\"\"\"\n", 2, 3},
        Case{"name = \"\"\"a\\ \t\r\n\n\xd0\xa7\"\"\"\n", 3, 1}}) {
    try {
      (void)parse_scenario_toml(c.text, "m.toml");
      ADD_FAILURE() << "accepted: " << c.text;
    } catch (const ParseError& e) {
      EXPECT_NE(std::string(e.what()).find("backslash"), std::string::npos) << e.what();
      EXPECT_EQ(e.where().line, c.line) << e.what();
      EXPECT_EQ(e.where().column, c.column) << e.what();
    }
  }
  const std::string base = scenario_to_toml(paper_scenario());
  for (const auto& [name, expected] :
       {std::pair<std::string, std::string>{"name = \"\"\"p\\\n  \\u00e4per\"\"\"", "p\xc3\xa4per"},
        std::pair<std::string, std::string>{"name = \"\"\"\xc3\xa9 \\\\ \xc3\xa9\"\"\"",
                                            "\xc3\xa9 \\ \xc3\xa9"}}) {
    std::string text = base;
    text.replace(text.find("name = \"paper\""), 14, name);
    EXPECT_EQ(parse_scenario_toml(text, "ok.toml").name, expected) << name;
  }
}

// TOML allows no raw control character but tab; toml++ could end a string with one in it where
// the non-ASCII scan did not (the kept fuzz input toml_unreachable_control_char_in_string).
TEST(ScenarioToml, ControlCharacterIsAPositionedError) {
  using namespace std::string_literals;
  struct Case {
    std::string text;
    std::size_t line, column;
  };
  for (const Case& c : {Case{"name = \"a\x01"
                             "b\"\n"s,
                             1, 10},
                        Case{"name = \"ab\"\n\n  \0x = 1\n"s, 3, 3}, Case{"# a\x7F comment\n"s, 1, 4}}) {
    try {
      (void)parse_scenario_toml(c.text, "c.toml");
      ADD_FAILURE() << "accepted: " << c.text;
    } catch (const ParseError& e) {
      EXPECT_NE(std::string(e.what()).find("control character"), std::string::npos) << e.what();
      EXPECT_EQ(e.where().line, c.line) << e.what();
      EXPECT_EQ(e.where().column, c.column) << e.what();
    }
  }
  // Tabs and CR LF line ends stay allowed.
  std::string text = scenario_to_toml(paper_scenario());
  for (std::size_t at = text.find('\n'); at != std::string::npos; at = text.find('\n', at + 2))
    text.insert(at, "\r");
  text.replace(text.find("name = "), 7, "name\t=\t");
  EXPECT_EQ(parse_scenario_toml(text, "crlf.toml").name, "paper");
}

}  // namespace
}  // namespace imfphd
