#pragma once
// A scenario: the world a simulation draws from (targets, sensor, clutter, true noise) and the
// models the filters assume, plus how the filters' noise mixture is obtained (fitted or oracle).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "imfphd/models/tracking_model.hpp"

namespace imfphd {

// A target with noiseless truth x_k = F x_{k-1}, alive on scans born..dies inclusive.
struct TargetSpec {
  int id = 0;
  int born = 1;
  int dies = 1;
  Vector initial_state;  // state at scan `born`
};

// How the filters obtain the noise mixture (ALGORITHMS.md section 6).
struct NoiseFitConfig {
  bool oracle = false;                    // hand the filters the true mixture
  std::size_t samples = 10000;            // noise samples drawn from the true mixture
  std::optional<std::size_t> components;  // fixed L; empty means choose by BIC
  std::size_t max_components = 4;         // L_max for BIC
  bool zero_mean = false;
  std::uint64_t seed = 1;
};

struct Scenario {
  std::string name;
  int scans = 100;  // K
  std::vector<TargetSpec> targets;
  // The true world: truth uses model.motion.F, measurements use model.measurement (H, p_D and the
  // true noise mixture) and model.clutter. The filters use the same models, with the noise
  // mixture replaced as noise_fit says.
  TrackingModel model;
  NoiseFitConfig noise_fit;

  // Throws InvalidArgument naming the first bad value.
  void validate() const;
};

// The paper's simulation (ALGORITHMS.md section 8), embedded as scenario "paper".
Scenario paper_scenario();

// The paper's targets among six times as many clutter points per scan, on a larger region, with an
// outlier mode ten times wider, embedded as scenario "dense" (docs/scenario-format.md says why):
// where the paper's per-model normaliser makes false tracks (ALGORITHMS.md section 3b).
Scenario dense_scenario();

// The names of the embedded scenarios ("paper", "dense"), and the scenario of one of them;
// embedded_scenario throws InvalidArgument for another name.
std::vector<std::string> embedded_scenario_names();
Scenario embedded_scenario(const std::string& name);

// T copies of `base` laid side by side in a near-square grid of columns ceil(sqrt(T)): targets,
// birth components and clutter boxes are copied and shifted by the region's extent; the clutter
// rate and J_max scale with T. Target ids and labels stay unique.
Scenario tile_scenario(const Scenario& base, int tiles);

}  // namespace imfphd
