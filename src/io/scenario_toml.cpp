#include "imfphd/io/scenario_toml.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <optional>
#include <sstream>
#include <system_error>
#include <utility>
#include <vector>

#include "imfphd/core/error.hpp"
#include "imfphd/gaussian/gaussian.hpp"

namespace imfphd {
namespace {

constexpr double kWeightTolerance = 1e-6;  // mixture weights and transition rows sum to 1 within this

std::string type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::table:
      return "a table";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    default:
      return "nothing";
  }
}

std::string str(std::int64_t v) {
  return std::to_string(v);
}

// Shortest representation that reads back to the same double, always spelled as a TOML float.
std::string format_double(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::string out = format_number(v);
  if (out.find_first_of(".e") == std::string::npos) out += ".0";
  return out;
}

// The document being read: every error carries this file name and a node's position.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  SourceLocation at(const toml::source_region& region) const {
    return {file_, static_cast<std::size_t>(region.begin.line),
            static_cast<std::size_t>(region.begin.column)};
  }
  [[noreturn]] void fail(const toml::source_region& region, const std::string& message) const {
    throw ParseError(at(region), message);
  }
  [[noreturn]] void fail(const toml::node& node, const std::string& message) const {
    fail(node.source(), message);
  }
  [[noreturn]] void fail_type(const toml::node& node, const std::string& name,
                              const std::string& expected) const {
    fail(node, name + " must be " + expected + ", got " + type_name(node));
  }

  double number(const toml::node& node, const std::string& name) const {
    double v = 0.0;
    if (const auto* i = node.as_integer())
      v = static_cast<double>(i->get());
    else if (const auto* f = node.as_floating_point())
      v = f->get();
    else
      fail_type(node, name, "a number");
    if (!std::isfinite(v)) fail(node, name + " must be finite");
    return v;
  }

  double non_negative(const toml::node& node, const std::string& name) const {
    const double v = number(node, name);
    if (v < 0.0) fail(node, name + " must be >= 0, got " + format_double(v));
    return v;
  }

  double probability(const toml::node& node, const std::string& name) const {
    const double v = number(node, name);
    if (v < 0.0 || v > 1.0) fail(node, name + " must be a probability in [0, 1], got " + format_double(v));
    return v;
  }

  std::int64_t integer(const toml::node& node, const std::string& name) const {
    const auto* i = node.as_integer();
    if (i == nullptr) fail_type(node, name, "an integer");
    return i->get();
  }

  int int_in(const toml::node& node, const std::string& name, std::int64_t lo, std::int64_t hi,
             const std::string& range_text) const {
    const std::int64_t v = integer(node, name);
    if (v < lo || v > hi) fail(node, name + " must be in " + range_text + ", got " + str(v));
    return static_cast<int>(v);
  }

  std::size_t count(const toml::node& node, const std::string& name, std::int64_t minimum) const {
    const std::int64_t v = integer(node, name);
    if (v < minimum) fail(node, name + " must be >= " + str(minimum) + ", got " + str(v));
    if (static_cast<std::uint64_t>(v) > std::numeric_limits<std::size_t>::max())
      fail(node, name + " is too large, got " + str(v));
    return static_cast<std::size_t>(v);
  }

  // A count in minimum..maximum (one of ScenarioFileLimits).
  std::size_t count_in(const toml::node& node, const std::string& name, std::int64_t minimum,
                       std::int64_t maximum) const {
    const std::int64_t v = integer(node, name);
    if (v < minimum || v > maximum)
      fail(node, name + " must be in " + str(minimum) + ".." + str(maximum) + ", got " + str(v));
    return static_cast<std::size_t>(v);
  }

  // TOML integers stop at 2^63 - 1, so larger seeds are written as decimal strings.
  std::uint64_t seed(const toml::node& node, const std::string& name) const {
    if (const auto* s = node.as_string()) {
      const std::string& text = s->get();
      std::uint64_t v = 0;
      const auto result = std::from_chars(text.data(), text.data() + text.size(), v);
      if (text.empty() || result.ec != std::errc{} || result.ptr != text.data() + text.size())
        fail(node, name + " must be an integer in 0..2^64-1 (as an integer or a decimal string), got \"" +
                       text + "\"");
      return v;
    }
    const std::int64_t v = integer(node, name);
    if (v < 0) fail(node, name + " must be >= 0, got " + str(v));
    return static_cast<std::uint64_t>(v);
  }

  bool boolean(const toml::node& node, const std::string& name) const {
    const auto* b = node.as_boolean();
    if (b == nullptr) fail_type(node, name, "a boolean");
    return b->get();
  }

  std::string string(const toml::node& node, const std::string& name) const {
    const auto* s = node.as_string();
    if (s == nullptr) fail_type(node, name, "a string");
    return s->get();
  }

  // `what_size` names where the expected size comes from, for the message.
  Vector vector(const toml::node& node, const std::string& name, Eigen::Index size,
                const std::string& what_size) const {
    const auto* a = node.as_array();
    if (a == nullptr) fail_type(node, name, "an array of numbers");
    if (static_cast<Eigen::Index>(a->size()) != size)
      fail(node, name + " has " + std::to_string(a->size()) + (a->size() == 1 ? " entry" : " entries") +
                     ", expected " + std::to_string(size) + " (" + what_size + ")");
    Vector v(size);
    for (std::size_t i = 0; i < a->size(); ++i)
      v[static_cast<Eigen::Index>(i)] = number(*a->get(i), name + "[" + std::to_string(i + 1) + "]");
    return v;
  }

  // A matrix written as an array of rows; rows < 0 or cols < 0 accepts any size of that side.
  Matrix matrix(const toml::node& node, const std::string& name, Eigen::Index rows, Eigen::Index cols,
                const std::string& what_size) const {
    const auto* a = node.as_array();
    if (a == nullptr) fail_type(node, name, "an array of rows");
    if (a->empty()) fail(node, name + " must have at least one row");
    std::size_t width = 0;
    for (std::size_t r = 0; r < a->size(); ++r) {
      const toml::node& row = *a->get(r);
      const std::string row_name = name + " row " + std::to_string(r + 1);
      const auto* ra = row.as_array();
      if (ra == nullptr) fail_type(row, row_name, "an array of numbers");
      if (r == 0) width = ra->size();
      if (ra->size() != width)
        fail(row, row_name + " has " + std::to_string(ra->size()) +
                      (ra->size() == 1 ? " entry" : " entries") + ", row 1 has " + std::to_string(width));
    }
    if (width == 0) fail(node, name + " must have at least one column");
    const auto n_rows = static_cast<Eigen::Index>(a->size());
    const auto n_cols = static_cast<Eigen::Index>(width);
    if ((rows >= 0 && n_rows != rows) || (cols >= 0 && n_cols != cols))
      fail(node, name + " must be " + (rows >= 0 ? std::to_string(rows) : std::string("?")) + "x" +
                     (cols >= 0 ? std::to_string(cols) : std::string("?")) + " (" + what_size + "), got " +
                     std::to_string(n_rows) + "x" + std::to_string(n_cols));
    Matrix M(n_rows, n_cols);
    for (std::size_t r = 0; r < a->size(); ++r) {
      const auto& ra = *a->get(r)->as_array();
      for (std::size_t c = 0; c < width; ++c)
        M(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) =
            number(*ra.get(c), name + "[" + std::to_string(r + 1) + "][" + std::to_string(c + 1) + "]");
    }
    return M;
  }

 private:
  std::string file_;
};

// One TOML table with its dotted name ("motion", "birth[2]", "" for the document).
class Table {
 public:
  Table(const Reader& reader, const toml::table& table, std::string name)
      : reader_(&reader), table_(&table), name_(std::move(name)) {}

  const toml::table& node() const { return *table_; }
  const std::string& name() const { return name_; }
  std::string key_name(std::string_view key) const {
    return name_.empty() ? std::string(key) : name_ + "." + std::string(key);
  }

  void allow_only(std::initializer_list<std::string_view> keys) const {
    for (const auto& [key, value] : *table_) {
      if (std::find(keys.begin(), keys.end(), key.str()) != keys.end()) continue;
      std::string known;
      for (const auto k : keys) known += (known.empty() ? "" : ", ") + std::string(k);
      reader_->fail(key.source(), "unknown key '" + std::string(key.str()) + "' " +
                                      (name_.empty() ? std::string("at top level") : "in " + name_) +
                                      " (known: " + known + ")");
    }
  }

  const toml::node* find(std::string_view key) const {
    const auto it = table_->find(key);
    return it == table_->end() ? nullptr : &it->second;
  }
  const toml::source_region& key_source(std::string_view key) const {
    return table_->find(key)->first.source();
  }

  const toml::node& required(std::string_view key) const {
    if (const auto* node = find(key)) return *node;
    missing("'" + std::string(key) + "'");
  }
  // `what` is the quoted key, or keys.
  [[noreturn]] void missing(const std::string& what) const {
    if (name_.empty()) throw ParseError(reader_->at({}), "missing required top-level key " + what);
    reader_->fail(*table_, name_ + " is missing required key " + what);
  }

  Table table(std::string_view key, const toml::node& node) const {
    const auto* t = node.as_table();
    if (t == nullptr) reader_->fail_type(node, key_name(key), "a table");
    return {*reader_, *t, key_name(key)};
  }

  // An array of tables ([[key]] headers, or an inline array of inline tables); may be empty.
  std::vector<Table> tables(std::string_view key, const toml::node& node) const {
    const auto* a = node.as_array();
    if (a == nullptr)
      reader_->fail_type(node, key_name(key), "an array of tables ([[" + key_name(key) + "]])");
    std::vector<Table> out;
    for (std::size_t i = 0; i < a->size(); ++i) {
      const std::string element = key_name(key) + "[" + std::to_string(i + 1) + "]";
      const auto* t = a->get(i)->as_table();
      if (t == nullptr) reader_->fail_type(*a->get(i), element, "a table");
      out.emplace_back(*reader_, *t, element);
    }
    return out;
  }

 private:
  const Reader* reader_;
  const toml::table* table_;
  std::string name_;
};

enum class Definiteness { positive, semi };

bool is_symmetric_positive_semidefinite(const Matrix& M) {
  const double scale = std::max(1.0, M.cwiseAbs().maxCoeff());
  if ((M - M.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) return false;
  const Eigen::SelfAdjointEigenSolver<Matrix> eig(M, Eigen::EigenvaluesOnly);
  return eig.eigenvalues().minCoeff() >= -1e-12 * scale;
}

// A covariance given in full (`key`) or by its diagonal (`key`_diag), exactly one of the two.
Matrix read_covariance(const Reader& r, const Table& t, const std::string& key, Eigen::Index n,
                       const std::string& what_size, Definiteness definiteness) {
  const std::string diag_key = key + "_diag";
  const auto* full = t.find(key);
  const auto* diag = t.find(diag_key);
  if (full != nullptr && diag != nullptr)
    r.fail(t.key_source(diag_key), t.name() + " gives both " + key + " and " + diag_key + "; give one");
  if (full == nullptr && diag == nullptr) t.missing("'" + key + "' (or '" + diag_key + "')");
  const toml::node& node = full != nullptr ? *full : *diag;
  const std::string name = t.key_name(full != nullptr ? key : diag_key);
  const Matrix M = full != nullptr ? r.matrix(node, name, n, n, what_size)
                                   : Matrix(r.vector(node, name, n, what_size).asDiagonal());
  if (definiteness == Definiteness::positive && !is_symmetric_positive_definite(M))
    r.fail(node, name + " must be symmetric positive definite");
  if (definiteness == Definiteness::semi && !is_symmetric_positive_semidefinite(M))
    r.fail(node, name + " must be symmetric positive semi-definite");
  return M;
}

// Where expected sizes come from, for the messages.
namespace Dims {
constexpr const char* kState = "the state dimension, from motion.F";
constexpr const char* kMeasurement = "the measurement dimension, from measurement.H";
}  // namespace Dims

void read_motion(const Reader& r, const Table& t, MotionModel& motion) {
  t.allow_only({"F", "Q", "Q_diag", "p_S"});
  motion.F = r.matrix(t.required("F"), t.key_name("F"), -1, -1, "square");
  if (motion.F.rows() != motion.F.cols())
    r.fail(t.required("F"), t.key_name("F") + " must be square, got " + std::to_string(motion.F.rows()) +
                                "x" + std::to_string(motion.F.cols()));
  const Eigen::Index nx = motion.F.rows();
  motion.Q = read_covariance(r, t, "Q", nx, Dims::kState, Definiteness::semi);
  if (const auto* p = t.find("p_S")) motion.p_S = r.probability(*p, t.key_name("p_S"));
}

SpawnModel read_spawn(const Reader& r, const Table& t, Eigen::Index nx) {
  t.allow_only({"w", "F", "d", "Q", "Q_diag"});
  SpawnModel s;
  s.w = r.non_negative(t.required("w"), t.key_name("w"));
  s.F = r.matrix(t.required("F"), t.key_name("F"), nx, nx, Dims::kState);
  s.d = r.vector(t.required("d"), t.key_name("d"), nx, Dims::kState);
  s.Q = read_covariance(r, t, "Q", nx, Dims::kState, Definiteness::semi);
  return s;
}

WeightedGaussian read_birth(const Reader& r, const Table& t, Eigen::Index nx) {
  t.allow_only({"w", "m", "P", "P_diag"});
  WeightedGaussian b;
  b.weight = r.non_negative(t.required("w"), t.key_name("w"));
  b.mean = r.vector(t.required("m"), t.key_name("m"), nx, Dims::kState);
  b.covariance = read_covariance(r, t, "P", nx, Dims::kState, Definiteness::positive);
  return b;
}

WeightedGaussian read_noise_component(const Reader& r, const Table& t, Eigen::Index nz) {
  t.allow_only({"w", "mu", "R", "R_diag"});
  WeightedGaussian c;
  c.weight = r.probability(t.required("w"), t.key_name("w"));
  c.mean = r.vector(t.required("mu"), t.key_name("mu"), nz, Dims::kMeasurement);
  c.covariance = read_covariance(r, t, "R", nz, Dims::kMeasurement, Definiteness::positive);
  return c;
}

Box read_box(const Reader& r, const Table& t, Eigen::Index nz) {
  t.allow_only({"lower", "upper"});
  Box b;
  b.lower = r.vector(t.required("lower"), t.key_name("lower"), nz, Dims::kMeasurement);
  b.upper = r.vector(t.required("upper"), t.key_name("upper"), nz, Dims::kMeasurement);
  if (!(b.upper.array() > b.lower.array()).all())
    r.fail(t.required("upper"),
           t.key_name("upper") + " must exceed " + t.key_name("lower") + " on every axis");
  return b;
}

bool boxes_overlap(const Box& a, const Box& b) {
  return (a.lower.cwiseMax(b.lower).array() < a.upper.cwiseMin(b.upper).array()).all();
}

void read_clutter(const Reader& r, const Table& t, ClutterModel& clutter, Eigen::Index nz) {
  t.allow_only({"rate", "region"});
  if (const auto* rate = t.find("rate")) {
    clutter.rate = r.non_negative(*rate, t.key_name("rate"));
    if (clutter.rate > ScenarioFileLimits::kClutterRate)
      r.fail(*rate, t.key_name("rate") + " must be at most " +
                        std::to_string(static_cast<long long>(ScenarioFileLimits::kClutterRate)) +
                        " clutter points per scan, got " + format_double(clutter.rate));
  }
  const toml::node& region = t.required("region");
  std::vector<Table> boxes;
  if (region.is_table())
    boxes.push_back(t.table("region", region));
  else
    boxes = t.tables("region", region);
  if (boxes.empty()) r.fail(region, t.key_name("region") + " must have at least one box");
  clutter.region.boxes.clear();
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const Box box = read_box(r, boxes[i], nz);
    for (std::size_t j = 0; j < i; ++j)
      if (boxes_overlap(box, clutter.region.boxes[j]))
        r.fail(boxes[i].node(),
               boxes[i].name() + " overlaps " + boxes[j].name() + "; boxes must be disjoint");
    clutter.region.boxes.push_back(box);
  }
}

void read_reduction(const Reader& r, const Table& t, ReductionParameters& p) {
  t.allow_only({"prune_threshold", "merge_threshold", "max_components"});
  if (const auto* n = t.find("prune_threshold"))
    p.prune_threshold = r.non_negative(*n, t.key_name("prune_threshold"));
  if (const auto* n = t.find("merge_threshold"))
    p.merge_threshold = r.non_negative(*n, t.key_name("merge_threshold"));
  if (const auto* n = t.find("max_components"))
    p.max_components = r.count(*n, t.key_name("max_components"), 1);
}

void read_gating(const Reader& r, const Table& t, GatingParameters& p) {
  t.allow_only({"enabled", "probability"});
  if (const auto* n = t.find("enabled")) p.enabled = r.boolean(*n, t.key_name("enabled"));
  if (const auto* n = t.find("probability")) {
    p.probability = r.number(*n, t.key_name("probability"));
    if (!(p.probability > 0.0 && p.probability < 1.0))
      r.fail(*n, t.key_name("probability") + " must be in (0, 1), got " + format_double(p.probability));
  }
}

void read_extraction(const Reader& r, const Table& t, ExtractionParameters& p) {
  t.allow_only({"weight_threshold"});
  if (const auto* n = t.find("weight_threshold"))
    p.weight_threshold = r.non_negative(*n, t.key_name("weight_threshold"));
}

void read_imf(const Reader& r, const Table& t, ImfParameters& p, std::size_t L) {
  t.allow_only({"transition"});
  const auto* n = t.find("transition");
  if (n == nullptr) return;
  const auto size = static_cast<Eigen::Index>(L);
  const std::string name = t.key_name("transition");
  const Matrix M = r.matrix(*n, name, size, size, "the number of [[noise]] components");
  const auto& rows = *n->as_array();
  for (Eigen::Index i = 0; i < size; ++i) {
    const auto& row = *rows.get(static_cast<std::size_t>(i));
    for (Eigen::Index j = 0; j < size; ++j)
      if (M(i, j) < 0.0)
        r.fail(*row.as_array()->get(static_cast<std::size_t>(j)),
               name + "[" + std::to_string(i + 1) + "][" + std::to_string(j + 1) + "] must be >= 0");
    if (std::abs(M.row(i).sum() - 1.0) > kWeightTolerance)
      r.fail(row, name + " row " + std::to_string(i + 1) + " sums to " + format_double(M.row(i).sum()) +
                      ", must sum to 1");
  }
  p.transition = M;
}

void read_smc(const Reader& r, const Table& t, SmcParameters& p) {
  t.allow_only({"particles_per_target", "birth_particles_per_component", "max_particles", "seed"});
  if (const auto* n = t.find("particles_per_target"))
    p.particles_per_target =
        r.count_in(*n, t.key_name("particles_per_target"), 1, ScenarioFileLimits::kParticlesPerTarget);
  if (const auto* n = t.find("birth_particles_per_component"))
    p.birth_particles_per_component =
        r.count_in(*n, t.key_name("birth_particles_per_component"), 0, ScenarioFileLimits::kBirthParticles);
  if (const auto* n = t.find("max_particles"))
    p.max_particles = r.count_in(*n, t.key_name("max_particles"), 1, ScenarioFileLimits::kParticles);
  if (const auto* n = t.find("seed")) p.seed = r.seed(*n, t.key_name("seed"));
}

void read_noise_fit(const Reader& r, const Table& t, NoiseFitConfig& c, Eigen::Index nz) {
  t.allow_only({"oracle", "samples", "components", "max_components", "zero_mean", "seed"});
  if (const auto* n = t.find("oracle")) c.oracle = r.boolean(*n, t.key_name("oracle"));
  if (const auto* n = t.find("samples"))
    c.samples = r.count_in(*n, t.key_name("samples"), 1, ScenarioFileLimits::kNoiseSamples);
  if (const auto* n = t.find("components"))
    c.components = r.count_in(*n, t.key_name("components"), 1, ScenarioFileLimits::kNoiseComponents);
  if (const auto* n = t.find("max_components"))
    c.max_components = r.count_in(*n, t.key_name("max_components"), 1, ScenarioFileLimits::kNoiseComponents);
  if (const auto* n = t.find("zero_mean")) c.zero_mean = r.boolean(*n, t.key_name("zero_mean"));
  if (const auto* n = t.find("seed")) c.seed = r.seed(*n, t.key_name("seed"));
  // A fixed L needs L (nz + 1) samples (mixture_fit.hpp); under BIC the fit tries only the L they support.
  const auto per_component = static_cast<std::size_t>(nz) + 1;
  if (c.components && *c.components > c.samples / per_component)
    r.fail(*t.find("components"), t.key_name("components") + " = " + std::to_string(*c.components) +
                                      " needs at least " + std::to_string(*c.components * per_component) +
                                      " samples (L (nz + 1)), but samples = " + std::to_string(c.samples));
  // Under BIC too: L = 1 needs nz + 1 samples (the fit itself would fail without a position).
  const auto* samples = t.find("samples");
  if (!c.oracle && !c.components && samples != nullptr && c.samples < per_component)
    r.fail(*samples, t.key_name("samples") + " = " + std::to_string(c.samples) +
                         " is too few to fit the noise: one component needs nz + 1 = " +
                         std::to_string(per_component) + " samples");
}

TargetSpec read_target(const Reader& r, const Table& t, int scans, Eigen::Index nx) {
  t.allow_only({"id", "born", "dies", "x0"});
  TargetSpec target;
  target.id = r.int_in(t.required("id"), t.key_name("id"), 0, INT_MAX, "0..2^31-1");
  const std::string K = std::to_string(scans);
  target.born = r.int_in(t.required("born"), t.key_name("born"), 1, scans, "1.." + K + " (1..scans)");
  target.dies = r.int_in(t.required("dies"), t.key_name("dies"), target.born, scans,
                         std::to_string(target.born) + ".." + K + " (born..scans)");
  target.initial_state = r.vector(t.required("x0"), t.key_name("x0"), nx, Dims::kState);
  return target;
}

Scenario read_document(const Reader& r, const toml::table& document, const ScenarioShape& shape) {
  const Table top(r, document, "");
  top.allow_only({"name", "scans", "motion", "spawn", "birth", "measurement", "noise", "clutter", "target",
                  "reduction", "gating", "extraction", "imf", "smc", "noise_fit"});
  Scenario s;
  s.name = r.string(top.required("name"), "name");
  if (s.name.empty()) r.fail(top.required("name"), "name must not be empty");
  if (const auto* n = top.find("scans"))
    s.scans = r.int_in(*n, "scans", 1, ScenarioFileLimits::kScans,
                       "1.." + std::to_string(ScenarioFileLimits::kScans));

  // Dimensions come from motion.F (state) and measurement.H (measurement); all else is checked against them.
  TrackingModel& model = s.model;
  const Table motion = top.table("motion", top.required("motion"));
  read_motion(r, motion, model.motion);
  const Eigen::Index nx = model.motion.F.rows();
  if (shape.state_dim > 0 && nx != shape.state_dim)
    r.fail(motion.required("F"), motion.key_name("F") + " is " + std::to_string(nx) + "x" +
                                     std::to_string(nx) + ", but " + shape.why +
                                     " needs a state of dimension " + std::to_string(shape.state_dim));

  const Table measurement = top.table("measurement", top.required("measurement"));
  measurement.allow_only({"H", "p_D"});
  model.measurement.H = r.matrix(measurement.required("H"), measurement.key_name("H"), -1, nx,
                                 "columns: " + std::string(Dims::kState));
  if (const auto* n = measurement.find("p_D"))
    model.measurement.p_D = r.probability(*n, measurement.key_name("p_D"));
  const Eigen::Index nz = model.measurement.H.rows();
  if (shape.measurement_dim > 0 && nz != shape.measurement_dim)
    r.fail(measurement.required("H"), measurement.key_name("H") + " has " + std::to_string(nz) +
                                          " rows, but " + shape.why + " needs measurements of dimension " +
                                          std::to_string(shape.measurement_dim));

  if (const auto* n = top.find("spawn"))
    for (const auto& t : top.tables("spawn", *n)) model.spawns.push_back(read_spawn(r, t, nx));

  for (const auto& t : top.tables("birth", top.required("birth")))
    model.birth.components.push_back(read_birth(r, t, nx));

  const toml::node& noise = top.required("noise");
  for (const auto& t : top.tables("noise", noise))
    model.measurement.noise.components.push_back(read_noise_component(r, t, nz));
  if (model.measurement.noise.components.empty()) r.fail(noise, "noise must have at least one component");
  double total = 0.0;
  for (const auto& c : model.measurement.noise.components) total += c.weight;
  if (std::abs(total - 1.0) > kWeightTolerance)
    r.fail(top.key_source("noise"), "noise weights w sum to " + format_double(total) + ", must sum to 1");

  read_clutter(r, top.table("clutter", top.required("clutter")), model.clutter, nz);

  for (const auto& t : top.tables("target", top.required("target"))) {
    TargetSpec target = read_target(r, t, s.scans, nx);
    for (std::size_t u = 0; u < s.targets.size(); ++u)
      if (s.targets[u].id == target.id)
        r.fail(t.required("id"), t.key_name("id") + " " + std::to_string(target.id) +
                                     " is already used by target[" + std::to_string(u + 1) + "]");
    s.targets.push_back(std::move(target));
  }

  if (const auto* n = top.find("reduction")) read_reduction(r, top.table("reduction", *n), model.reduction);
  if (const auto* n = top.find("gating")) read_gating(r, top.table("gating", *n), model.gating);
  if (const auto* n = top.find("extraction"))
    read_extraction(r, top.table("extraction", *n), model.extraction);
  if (const auto* n = top.find("imf"))
    read_imf(r, top.table("imf", *n), model.imf, model.measurement.noise.components.size());
  if (const auto* n = top.find("smc")) read_smc(r, top.table("smc", *n), model.smc);
  if (const auto* n = top.find("noise_fit")) read_noise_fit(r, top.table("noise_fit", *n), s.noise_fit, nz);
  // A transition matrix's rows and columns are the [[noise]] components. A fitted mixture has its
  // own components (ordered by weight, their number chosen by BIC), which the matrix does not name.
  if (model.imf.transition && !s.noise_fit.oracle) {
    const Table imf = top.table("imf", *top.find("imf"));
    r.fail(*imf.find("transition"),
           imf.key_name("transition") +
               " is given for the [[noise]] components, but the filters use a mixture "
               "fitted to noise samples (noise_fit.oracle = false), whose components it "
               "does not name: set noise_fit.oracle = true, or leave the transition out");
  }

  // The library's own check, for anything the per-key checks above missed; the message names the part,
  // which is mapped back to its table.
  try {
    s.validate();
  } catch (const InvalidArgument& e) {
    const std::string message = e.what();
    const auto names = [&message](std::string_view part) {
      return message.rfind(part, 0) == 0 && message.size() > part.size() &&
             !(std::isalnum(static_cast<unsigned char>(message[part.size()])) || message[part.size()] == '_');
    };
    for (const auto& [key, value] : document)
      if (names(key.str())) r.fail(value, message);
    if (names("region") && top.find("clutter") != nullptr) r.fail(*top.find("clutter"), message);
    throw ParseError(r.at({}), message);
  }
  return s;
}

// ---- writing ----

std::string quote(const std::string& text) {
  std::string out = "\"";
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20 || c == 0x7f) {
      char buffer[8];
      std::snprintf(buffer, sizeof buffer, "\\u%04x", static_cast<unsigned>(c));
      out += buffer;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

std::string format_vector(const Vector& v) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) out += (i > 0 ? ", " : "") + format_double(v[i]);
  return out + "]";
}

std::string format_matrix(const Matrix& M) {
  if (M.rows() == 1) return "[" + format_vector(M.row(0).transpose()) + "]";
  std::string out = "[\n";
  for (Eigen::Index i = 0; i < M.rows(); ++i) out += "  " + format_vector(M.row(i).transpose()) + ",\n";
  return out + "]";
}

bool is_diagonal(const Matrix& M) {
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    for (Eigen::Index j = 0; j < M.cols(); ++j)
      if (i != j && M(i, j) != 0.0) return false;
  return M.rows() == M.cols();
}

// Diagonal covariances are written as `key_diag`, which reads back to the same matrix.
std::string format_covariance(const std::string& key, const Matrix& M) {
  if (is_diagonal(M)) return key + "_diag = " + format_vector(M.diagonal()) + "\n";
  return key + " = " + format_matrix(M) + "\n";
}

std::string format_seed(std::uint64_t seed) {
  const auto text = std::to_string(seed);
  return seed > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()) ? quote(text) : text;
}

}  // namespace

namespace {
// toml++ 3.3 reaches an unreachable branch (undefined behaviour) on some non-ASCII characters
// where whitespace may stand, so every non-ASCII byte outside strings and comments is rejected
// here first, with its position; TOML allows non-ASCII only there anyway. Inside multi-line basic
// strings the two places where toml++ asks the same question are checked too.
void reject_non_ascii_outside_strings(std::string_view text, const std::string& source_name) {
  std::size_t i = text.substr(0, 3) == "\xEF\xBB\xBF" ? 3 : 0;
  std::size_t line = 1, line_start = i;
  const auto fail_with = [&](std::size_t at, const char* what) {
    throw ParseError(SourceLocation{source_name, line, at - line_start + 1}, what);
  };
  const auto fail = [&](std::size_t at) { fail_with(at, "non-ASCII character outside a string or comment"); };
  const auto non_ascii = [&](std::size_t at) {
    return at < text.size() && static_cast<unsigned char>(text[at]) >= 0x80;
  };
  // In a multi-line basic string toml++ asks the same whitespace question of the character after
  // a backslash, and of the first one after a line-ending backslash's spaces and line breaks.
  // The first is an invalid escape anyway; the second is valid TOML, refused with a way round it.
  const auto skip_multi_line_escape = [&] {
    if (non_ascii(i + 1)) fail_with(i + 1, "non-ASCII character after a backslash (not an escape)");
    std::size_t k = i + 1;
    while (k < text.size() && (text[k] == ' ' || text[k] == '\t')) ++k;
    if (k < text.size() && text[k] == '\r') ++k;
    if (k >= text.size() || text[k] != '\n') {
      i += 2;  // an ordinary escape (or a stray backslash toml++ reports)
      return;
    }
    for (i = k; i < text.size() && (text[i] == ' ' || text[i] == '\t' || text[i] == '\r' || text[i] == '\n');
         ++i)
      if (text[i] == '\n') {
        ++line;
        line_start = i + 1;
      }
    if (non_ascii(i))
      fail_with(i,
                "non-ASCII character first after a line-ending backslash, which the TOML reader cannot take "
                "(write it as a \\u escape)");
  };
  const auto skip_string = [&](std::string_view quote, bool escapes) {
    i += quote.size();
    while (i < text.size() && text.substr(i, quote.size()) != quote) {
      if (text[i] == '\n') {
        if (quote.size() == 1) return;  // an unterminated one-line string: toml++ reports it
        ++line;
        line_start = i + 1;
      }
      if (escapes && text[i] == '\\' && quote.size() == 3)
        skip_multi_line_escape();
      else
        i += escapes && text[i] == '\\' ? 2 : 1;
    }
    i += quote.size();
  };
  // TOML allows no control character but tab (and CR LF line ends) anywhere, raw; with them
  // toml++ can read a string's end differently from this scan, so they are rejected first.
  for (std::size_t k = i, ln = 1, ls = i; k < text.size(); ++k) {
    const auto b = static_cast<unsigned char>(text[k]);
    if (b == '\n') {
      ++ln;
      ls = k + 1;
    } else if ((b < 0x20 && b != '\t' && b != '\r') || b == 0x7F) {
      char code[8];
      std::snprintf(code, sizeof code, "0x%02X", b);
      throw ParseError(SourceLocation{source_name, ln, k - ls + 1},
                       std::string("control character ") + code + " (write it as an escape inside a string)");
    }
  }
  // A quote opens a string only where a key or value can start (line start, or after = [ , { .).
  // A quote inside a bare token such as `0xZ"` opens nothing for toml++, which reads on through
  // the token, so what follows it is checked like any other text.
  // A '.' separates the parts of a dotted key (a.'b') only where a key stands: before a line's
  // '=', in a table header, or in an inline table before its '='. After a value's point
  // (`p_S = 0.'`) a quote opens nothing for toml++, which reads on through the value.
  char last = '\n';           // the last character outside strings, spaces and tabs on this line
  std::string open_brackets;  // the '[' and '{' open where the scan is
  bool key_position = true;
  const auto opens_here = [&] {
    if (last == '.') return key_position;
    return last == '\n' || std::string_view("=[,{").find(last) != std::string_view::npos;
  };
  const auto track_structure = [&](char c) {
    if (c == '=') {
      key_position = false;
    } else if (c == '[' || c == '{') {
      open_brackets.push_back(c);
      if (c == '{') key_position = true;
    } else if (c == ']' || c == '}') {
      if (!open_brackets.empty()) open_brackets.pop_back();
    } else if (c == ',') {
      key_position = !open_brackets.empty() && open_brackets.back() == '{';
    }
  };
  while (i < text.size()) {
    const char c = text[i];
    const bool quote = c == '"' || c == '\'';
    if (c == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
    } else if (quote && !opens_here()) {
      ++i;
    } else if (text.substr(i, 3) == "\"\"\"") {
      skip_string("\"\"\"", true);
    } else if (text.substr(i, 3) == "'''") {
      skip_string("'''", false);
    } else if (c == '"') {
      skip_string("\"", true);
    } else if (c == '\'') {
      skip_string("'", false);
    } else if (c == '\n') {
      ++line;
      line_start = ++i;
      last = '\n';
      // A header's '[' closes on its line; an array may go on over lines, its items values.
      if (!open_brackets.empty() && open_brackets.back() == '{') open_brackets.clear();
      key_position = open_brackets.empty();
    } else if (static_cast<unsigned char>(c) >= 0x80) {
      fail(i);
    } else {
      if (c != ' ' && c != '\t') last = c;
      track_structure(c);
      ++i;
    }
    if (quote) last = c;  // after a string, or a quote inside a token
  }
}
// toml++ 3.3 garbles a quoted key in its "cannot redefine existing <type> 'key'" message ('"rate"'
// came out as '"rarate" '). The error points at the value, so the key is read from the source:
// the text before that line's last '=' ahead of the column, back to the line's start or the
// inline table's '{' or ','.
std::string redefinition_message(std::string_view text, const toml::parse_error& e) {
  std::string message(e.description());
  const std::string_view marker = "cannot redefine existing ";
  const std::size_t at = message.find(marker);
  const std::size_t quote = at == std::string::npos ? at : message.find('\'', at + marker.size());
  const auto line_number = static_cast<std::size_t>(e.source().begin.line);
  const auto column = static_cast<std::size_t>(e.source().begin.column);
  if (quote == std::string::npos || line_number == 0 || column == 0) return message;
  std::size_t begin = 0;
  for (std::size_t n = 1; n < line_number && begin != std::string_view::npos; ++n) {
    begin = text.find('\n', begin);
    if (begin != std::string_view::npos) ++begin;
  }
  if (begin == std::string_view::npos) return message;
  const std::string_view line = text.substr(begin, std::min(column - 1, text.size() - begin));
  const std::size_t equals = line.rfind('=');
  if (equals == std::string_view::npos) return message;
  std::string_view key = line.substr(0, equals);
  if (const std::size_t open = key.find_last_of("{,"); open != std::string_view::npos)
    key.remove_prefix(open + 1);
  while (!key.empty() && (key.front() == ' ' || key.front() == '\t')) key.remove_prefix(1);
  while (!key.empty() && (key.back() == ' ' || key.back() == '\t')) key.remove_suffix(1);
  if (key.empty()) return message;
  const bool quoted = key.front() == '"' || key.front() == '\'';  // shown as written
  return message.substr(0, quote) + (quoted ? std::string(key) : "'" + std::string(key) + "'");
}

}  // namespace

Scenario parse_scenario_toml(std::string_view text, const std::string& source_name,
                             const ScenarioShape& shape) {
  const Reader reader(source_name);
  reject_non_ascii_outside_strings(text, source_name);
  toml::table document;
  try {
    document = toml::parse(text, std::string_view(source_name));
  } catch (const toml::parse_error& e) {
    reader.fail(e.source(), redefinition_message(text, e));
  }
  return read_document(reader, document, shape);
}

Scenario read_scenario_toml(const std::filesystem::path& path, const ScenarioShape& shape) {
  // A folder opens as an empty stream on Linux, which would read as a scenario without keys.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ParseError(SourceLocation{path.string(), 0, 0}, "cannot read scenario file: it is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int error = errno;
    throw ParseError(SourceLocation{path.string(), 0, 0},
                     std::string("cannot open scenario file (") + std::strerror(error) + ")");
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ParseError(SourceLocation{path.string(), 0, 0}, "cannot read scenario file");
  return parse_scenario_toml(text.str(), path.string(), shape);
}

std::string noise_mixture_to_toml(const GaussianMixture& mixture) {
  std::ostringstream out;
  for (const auto& c : mixture.components) {
    out << (&c == &mixture.components.front() ? "" : "\n") << "[[noise]]\n";
    out << "w = " << format_double(c.weight) << "\n";
    out << "mu = " << format_vector(c.mean) << "\n";
    out << format_covariance("R", c.covariance);
  }
  return out.str();
}

std::string scenario_to_toml(const Scenario& s) {
  const TrackingModel& model = s.model;
  std::ostringstream out;
  out << "# imfphd scenario (format: docs/scenario-format.md)\n";
  out << "name = " << quote(s.name) << "\n";
  out << "scans = " << s.scans << "  # K\n";
  // Empty arrays of tables must be plain keys, which TOML only allows before the first table header.
  if (model.birth.components.empty()) out << "birth = []\n";
  if (s.targets.empty()) out << "target = []\n";

  out << "\n# x_k = F x_{k-1} + q, q ~ N(0, Q); p_S is the survival probability.\n[motion]\n";
  out << "F = " << format_matrix(model.motion.F) << "\n";
  out << format_covariance("Q", model.motion.Q);
  out << "p_S = " << format_double(model.motion.p_S) << "\n";

  if (!model.spawns.empty()) out << "\n# Spawning: beta(x | x') = w N(x; F x' + d, Q).\n";
  for (const auto& spawn : model.spawns) {
    out << (&spawn == &model.spawns.front() ? "" : "\n") << "[[spawn]]\n";
    out << "w = " << format_double(spawn.w) << "\n";
    out << "F = " << format_matrix(spawn.F) << "\n";
    out << "d = " << format_vector(spawn.d) << "\n";
    out << format_covariance("Q", spawn.Q);
  }

  if (!model.birth.components.empty())
    out << "\n# Birth intensity: sum of w N(m, P); w is the expected number of births per scan.\n";
  for (const auto& b : model.birth.components) {
    out << (&b == &model.birth.components.front() ? "" : "\n") << "[[birth]]\n";
    out << "w = " << format_double(b.weight) << "\n";
    out << "m = " << format_vector(b.mean) << "\n";
    out << format_covariance("P", b.covariance);
  }

  out << "\n# z = H x + r; p_D is the detection probability.\n[measurement]\n";
  out << "H = " << format_matrix(model.measurement.H) << "\n";
  out << "p_D = " << format_double(model.measurement.p_D) << "\n";

  out << "\n# The true measurement noise r ~ sum of w N(mu, R); the weights sum to 1.\n";
  out << noise_mixture_to_toml(model.measurement.noise);

  out << "\n# Poisson clutter, `rate` points per scan on average, uniform on the region's "
         "boxes.\n[clutter]\n";
  out << "rate = " << format_double(model.clutter.rate) << "\n";
  const bool one_box = model.clutter.region.boxes.size() == 1;
  for (const auto& box : model.clutter.region.boxes) {
    out << "\n" << (one_box ? "[clutter.region]\n" : "[[clutter.region]]\n");
    out << "lower = " << format_vector(box.lower) << "\n";
    out << "upper = " << format_vector(box.upper) << "\n";
  }

  if (!s.targets.empty())
    out << "\n# Targets: noiseless truth x_k = F x_{k-1} on scans born..dies; x0 is the state at scan "
           "born.\n";
  for (const auto& t : s.targets) {
    out << (&t == &s.targets.front() ? "" : "\n") << "[[target]]\n";
    out << "id = " << t.id << "\n";
    out << "born = " << t.born << "\n";
    out << "dies = " << t.dies << "\n";
    out << "x0 = " << format_vector(t.initial_state) << "\n";
  }

  out << "\n# Filter tuning.\n[reduction]\n";
  out << "prune_threshold = " << format_double(model.reduction.prune_threshold) << "  # T\n";
  out << "merge_threshold = " << format_double(model.reduction.merge_threshold) << "  # U\n";
  out << "max_components = " << model.reduction.max_components << "  # J_max\n";
  out << "\n[gating]\n";
  out << "enabled = " << (model.gating.enabled ? "true" : "false") << "\n";
  out << "probability = " << format_double(model.gating.probability) << "  # P_G\n";
  out << "\n[extraction]\n";
  out << "weight_threshold = " << format_double(model.extraction.weight_threshold) << "\n";
  if (model.imf.transition) {
    out << "\n# IMF model transition matrix (row-stochastic, L x L).\n[imf]\n";
    out << "transition = " << format_matrix(*model.imf.transition) << "\n";
  }
  out << "\n[smc]\n";
  out << "particles_per_target = " << model.smc.particles_per_target << "\n";
  out << "birth_particles_per_component = " << model.smc.birth_particles_per_component << "\n";
  out << "max_particles = " << model.smc.max_particles << "\n";
  out << "seed = " << format_seed(model.smc.seed) << "\n";

  out << "\n# How the filters get their noise mixture: the true one (oracle) or one fitted to samples.\n";
  out << "[noise_fit]\n";
  out << "oracle = " << (s.noise_fit.oracle ? "true" : "false") << "\n";
  out << "samples = " << s.noise_fit.samples << "\n";
  if (s.noise_fit.components) out << "components = " << *s.noise_fit.components << "  # fixed L\n";
  out << "max_components = " << s.noise_fit.max_components << "  # L_max for BIC\n";
  out << "zero_mean = " << (s.noise_fit.zero_mean ? "true" : "false") << "\n";
  out << "seed = " << format_seed(s.noise_fit.seed) << "\n";
  return out.str();
}

}  // namespace imfphd
