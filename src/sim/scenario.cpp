#include "imfphd/sim/scenario.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "imfphd/core/error.hpp"

namespace imfphd {

void Scenario::validate() const {
  if (scans < 1) throw InvalidArgument("scans must be >= 1");
  model.validate();
  for (std::size_t t = 0; t < targets.size(); ++t) {
    const auto& target = targets[t];
    const std::string which = "target " + std::to_string(target.id);
    if (target.born < 1 || target.born > scans) throw InvalidArgument(which + ": born must be in 1..scans");
    if (target.dies < target.born || target.dies > scans)
      throw InvalidArgument(which + ": dies must be in born..scans");
    if (target.initial_state.size() != model.state_dim() || !target.initial_state.allFinite())
      throw InvalidArgument(which + ": initial state must be a finite " + std::to_string(model.state_dim()) +
                            "-vector");
    for (std::size_t u = 0; u < t; ++u)
      if (targets[u].id == target.id) throw InvalidArgument(which + ": id is used twice");
  }
  if (noise_fit.samples < 1) throw InvalidArgument("noise_fit.samples must be >= 1");
  if (noise_fit.components && *noise_fit.components < 1)
    throw InvalidArgument("noise_fit.components must be >= 1");
  if (noise_fit.max_components < 1) throw InvalidArgument("noise_fit.max_components must be >= 1");
  // The matrix's rows and columns are the given noise components, not a fitted mixture's.
  if (model.imf.transition && !noise_fit.oracle)
    throw InvalidArgument(
        "imf.transition needs noise_fit.oracle = true: a fitted mixture has components of its own");
}

Scenario paper_scenario() {
  Scenario s;
  s.name = "paper";
  s.scans = 100;
  const double dt = 1.0;

  auto& motion = s.model.motion;
  motion.F.setIdentity(4, 4);
  motion.F(0, 1) = dt;
  motion.F(2, 3) = dt;
  motion.Q = Vector{{0.01, 0.1, 0.01, 0.1}}.asDiagonal();
  motion.p_S = 0.99;

  const Matrix P_b = Vector::Constant(4, 100.0).asDiagonal();
  for (const auto& [px, py] : {std::pair{20.0, 20.0}, {180.0, 30.0}, {30.0, 170.0}, {100.0, 20.0}})
    s.model.birth.components.push_back({0.03, Vector{{px, 0.0, py, 0.0}}, P_b});

  auto& sensor = s.model.measurement;
  sensor.H = Matrix::Zero(2, 4);
  sensor.H(0, 0) = 1.0;
  sensor.H(1, 2) = 1.0;
  sensor.p_D = 0.98;
  sensor.noise.components = {{0.7, Vector::Zero(2), 0.01 * Matrix::Identity(2, 2)},
                             {0.3, Vector::Zero(2), 100.0 * Matrix::Identity(2, 2)}};

  s.model.clutter.rate = 10.0;
  s.model.clutter.region.boxes = {Box{Vector{{0.0, 0.0}}, Vector{{200.0, 200.0}}}};

  s.targets = {{1, 1, 70, Vector{{20.0, 1.5, 20.0, 1.0}}},
               {2, 1, 100, Vector{{180.0, -1.0, 30.0, 1.4}}},
               {3, 20, 100, Vector{{30.0, 1.3, 170.0, -1.2}}},
               {4, 40, 100, Vector{{100.0, 0.2, 20.0, 1.5}}}};

  s.noise_fit.oracle = false;
  s.noise_fit.samples = 10000;
  s.noise_fit.max_components = 4;
  s.noise_fit.seed = 1;
  return s;
}

Scenario dense_scenario() {
  Scenario s = paper_scenario();
  s.name = "dense";
  // 60 clutter points per scan on a 2000 x 2000 region centred on the paper's square (density
  // 1.5e-5 per unit area), and an outlier mode ten times wider than the paper's (sigma 100), whose
  // peak density 0.3 / (2 pi 1e4) = 4.8e-6 is near the clutter density: docs/scenario-format.md.
  s.model.clutter.rate = 60.0;
  s.model.clutter.region.boxes = {Box{Vector{{-900.0, -900.0}}, Vector{{1100.0, 1100.0}}}};
  s.model.measurement.noise.components = {{0.7, Vector::Zero(2), 0.01 * Matrix::Identity(2, 2)},
                                          {0.3, Vector::Zero(2), 1e4 * Matrix::Identity(2, 2)}};
  return s;
}

std::vector<std::string> embedded_scenario_names() {
  return {"paper", "dense"};
}

Scenario embedded_scenario(const std::string& name) {
  if (name == "paper") return paper_scenario();
  if (name == "dense") return dense_scenario();
  throw InvalidArgument("unknown embedded scenario '" + name + "' (known: paper, dense)");
}

Scenario tile_scenario(const Scenario& base, int tiles) {
  if (tiles < 1) throw InvalidArgument("tile_scenario: tiles must be >= 1");
  base.validate();
  const Box extent = base.model.clutter.region.bounds();
  const Vector size = extent.upper - extent.lower;
  if (size.size() != 2) throw InvalidArgument("tile_scenario: needs a 2-D measurement space");
  const auto columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(tiles))));

  // The state offset that moves H x by a measurement-space offset (H's pseudo-inverse; H' for a selector).
  const Matrix H_pinv = base.model.measurement.H.completeOrthogonalDecomposition().pseudoInverse();

  Scenario out = base;
  out.name = base.name + "-x" + std::to_string(tiles);
  out.targets.clear();
  out.model.birth.components.clear();
  out.model.clutter.region.boxes.clear();
  // Tile t shifts the ids by t times their span, so the tiles' ranges of ids never meet
  // (ids 1..4 give 5..8, 9..12, ...; ids 0..3 give 4..7).
  std::int64_t min_id = 0, max_id = 0;
  for (std::size_t i = 0; i < base.targets.size(); ++i) {
    min_id = i == 0 ? base.targets[i].id : std::min<std::int64_t>(min_id, base.targets[i].id);
    max_id = i == 0 ? base.targets[i].id : std::max<std::int64_t>(max_id, base.targets[i].id);
  }
  const std::int64_t id_span = max_id - min_id + 1;
  if (!base.targets.empty() && max_id + (tiles - 1) * id_span > std::numeric_limits<int>::max())
    throw InvalidArgument("tile_scenario: " + std::to_string(tiles) + " tiles of target ids " +
                          std::to_string(min_id) + ".." + std::to_string(max_id) +
                          " run past the largest id (" + std::to_string(std::numeric_limits<int>::max()) +
                          ")");
  for (int tile = 0; tile < tiles; ++tile) {
    const Vector offset = Vector{{size[0] * (tile % columns), size[1] * (tile / columns)}};
    const Vector state_offset = H_pinv * offset;
    for (auto t : base.targets) {
      t.id += static_cast<int>(tile * id_span);
      t.initial_state += state_offset;
      out.targets.push_back(t);
    }
    for (auto b : base.model.birth.components) {
      b.mean += state_offset;
      out.model.birth.components.push_back(b);
    }
    for (auto box : base.model.clutter.region.boxes) {
      box.lower += offset;
      box.upper += offset;
      out.model.clutter.region.boxes.push_back(box);
    }
  }
  out.model.clutter.rate = base.model.clutter.rate * tiles;
  out.model.reduction.max_components = base.model.reduction.max_components * static_cast<std::size_t>(tiles);
  return out;
}

}  // namespace imfphd
