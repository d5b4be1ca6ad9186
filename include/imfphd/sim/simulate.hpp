#pragma once
// The simulation stages: scenario -> truth -> measurements (Vo's gen_truth / gen_meas).
#include <cstdint>

#include "imfphd/gaussian/random.hpp"
#include "imfphd/sim/scenario.hpp"
#include "imfphd/core/truth.hpp"

namespace imfphd {

// Noiseless truth: each target moves by motion.F from its state at birth. Throws
// InvalidArgument if the scenario is not valid (Scenario::validate) or a state overflows (is not
// finite), naming the target and the scan.
Truth generate_truth(const Scenario& scenario);

// One scan's measurements per live target (detected with p_D, noise from the true mixture,
// one mode per measurement) and Poisson clutter uniform on the clutter region, in a random
// order (drawn from a stream seeded from rng, so the values do not depend on it). Throws
// InvalidArgument, naming the target and the scan, for a detection that is not finite.
MeasurementHistory generate_measurements(const Scenario& scenario, const Truth& truth, Rng& rng);

// A whole simulated run with the generator seeded from derive_seed(master_seed, run).
struct SimulatedRun {
  Truth truth;
  MeasurementHistory measurements;
};
SimulatedRun simulate_run(const Scenario& scenario, std::uint64_t master_seed, std::uint64_t run);

}  // namespace imfphd
