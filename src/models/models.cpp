#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "imfphd/core/error.hpp"
#include "imfphd/gaussian/gaussian.hpp"
#include "imfphd/models/tracking_model.hpp"

namespace imfphd {
namespace {

bool is_probability(double p) {
  return p >= 0.0 && p <= 1.0;
}

void require_shape(const Matrix& M, Eigen::Index rows, Eigen::Index cols, const std::string& what) {
  if (M.rows() != rows || M.cols() != cols)
    throw InvalidArgument(what + " must be " + std::to_string(rows) + "x" + std::to_string(cols) + ", got " +
                          std::to_string(M.rows()) + "x" + std::to_string(M.cols()));
  if (!M.allFinite()) throw InvalidArgument(what + " has a non-finite entry");
}

void require_spd(const Matrix& M, Eigen::Index n, const std::string& what) {
  require_shape(M, n, n, what);
  if (!is_symmetric_positive_definite(M)) throw InvalidArgument(what + " is not symmetric positive definite");
}

// Process noise may be singular (for example noise on velocity only), but must be a covariance.
void require_psd(const Matrix& M, Eigen::Index n, const std::string& what) {
  require_shape(M, n, n, what);
  const double scale = std::max(1.0, M.cwiseAbs().maxCoeff());
  if ((M - M.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale)
    throw InvalidArgument(what + " is not symmetric");
  const Eigen::SelfAdjointEigenSolver<Matrix> eig(M);
  if (eig.eigenvalues().minCoeff() < -1e-12 * scale)
    throw InvalidArgument(what + " is not positive semi-definite");
}

}  // namespace

double Region::volume() const {
  double v = 0.0;
  for (const auto& b : boxes) v += b.volume();
  return v;
}

double Box::log_volume() const {
  double log_v = 0.0;
  for (Eigen::Index i = 0; i < lower.size(); ++i) {
    const double width = upper[i] - lower[i];
    // A width above the largest double (bounds near +-DBL_MAX) is twice a finite half-width.
    log_v +=
        std::isfinite(width) ? std::log(width) : std::log(0.5 * upper[i] - 0.5 * lower[i]) + std::log(2.0);
  }
  return log_v;
}

std::vector<double> Region::relative_volumes() const {
  std::vector<double> out;
  double largest = -std::numeric_limits<double>::infinity();
  for (const auto& b : boxes) largest = std::max(largest, b.log_volume());
  for (const auto& b : boxes) out.push_back(std::exp(b.log_volume() - largest));
  return out;
}

double Region::log_volume() const {
  if (boxes.empty()) return -std::numeric_limits<double>::infinity();
  double largest = -std::numeric_limits<double>::infinity();
  for (const auto& b : boxes) largest = std::max(largest, b.log_volume());
  double relative = 0.0;
  for (double r : relative_volumes()) relative += r;
  return largest + std::log(relative);
}

Box Region::bounds() const {
  if (boxes.empty()) throw InvalidArgument("region has no boxes");
  Box out = boxes.front();
  for (const auto& b : boxes) {
    out.lower = out.lower.cwiseMin(b.lower);
    out.upper = out.upper.cwiseMax(b.upper);
  }
  return out;
}

void Region::validate() const {
  if (boxes.empty()) throw InvalidArgument("region has no boxes");
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const auto& b = boxes[i];
    const std::string which = "region box " + std::to_string(i + 1);
    if (b.lower.size() != dim() || b.upper.size() != dim())
      throw InvalidArgument(which + ": dimension mismatch");
    if (!b.lower.allFinite() || !b.upper.allFinite())
      throw InvalidArgument(which + ": bounds are not finite");
    if (!(b.upper.array() > b.lower.array()).all())
      throw InvalidArgument(which + ": upper must exceed lower");
  }
}

void MotionModel::validate() const {
  if (F.rows() < 1) throw InvalidArgument("motion.F is empty");
  require_shape(F, F.rows(), F.rows(), "motion.F");
  require_psd(Q, F.rows(), "motion.Q");
  if (!is_probability(p_S)) throw InvalidArgument("motion.p_S must be in [0, 1]");
}

double BirthModel::mass() const {
  double total = 0.0;
  for (const auto& c : components) total += c.weight;
  return total;
}

void BirthModel::validate(Eigen::Index state_dim) const {
  for (std::size_t b = 0; b < components.size(); ++b) {
    const auto& c = components[b];
    const std::string which = "birth component " + std::to_string(b + 1);
    if (!(c.weight >= 0.0) || !std::isfinite(c.weight))
      throw InvalidArgument(which + ": weight must be >= 0");
    require_shape(c.mean, state_dim, 1, which + " mean");
    require_spd(c.covariance, state_dim, which + " covariance");
  }
}

void MeasurementModel::validate(Eigen::Index state_dim) const {
  if (H.rows() < 1) throw InvalidArgument("measurement.H is empty");
  require_shape(H, H.rows(), state_dim, "measurement.H");
  if (!is_probability(p_D)) throw InvalidArgument("measurement.p_D must be in [0, 1]");
  try {
    noise.validate();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(std::string("measurement noise: ") + e.what());
  }
  if (noise.dim() != H.rows())
    throw InvalidArgument("measurement noise dimension " + std::to_string(noise.dim()) +
                          " differs from H's " + std::to_string(H.rows()) + " rows");
}

double ClutterModel::intensity() const {
  constexpr double kLargest = std::numeric_limits<double>::max();
  if (rate == 0.0) return 0.0;
  const double volume = region.volume();
  if (volume > 0.0 && volume < std::numeric_limits<double>::infinity())
    return std::min(rate / volume, kLargest);
  // From the log volume: a region whose volume overflows a double still has a (tiny) density,
  // one whose volume underflows a (huge) one, capped at the largest double.
  return std::min(std::exp(std::log(rate) - region.log_volume()), kLargest);
}

void ClutterModel::validate(Eigen::Index measurement_dim) const {
  if (!(rate >= 0.0) || !std::isfinite(rate)) throw InvalidArgument("clutter.rate must be finite and >= 0");
  region.validate();
  if (region.dim() != measurement_dim)
    throw InvalidArgument("clutter region dimension differs from the measurement's");
}

void TrackingModel::validate() const {
  motion.validate();
  const Eigen::Index nx = state_dim();
  for (std::size_t s = 0; s < spawns.size(); ++s) {
    const std::string which = "spawn " + std::to_string(s + 1);
    if (!(spawns[s].w >= 0.0) || !std::isfinite(spawns[s].w))
      throw InvalidArgument(which + ": weight must be finite and >= 0");
    require_shape(spawns[s].F, nx, nx, which + " F");
    require_shape(spawns[s].d, nx, 1, which + " d");
    require_psd(spawns[s].Q, nx, which + " Q");
  }
  birth.validate(nx);
  measurement.validate(nx);
  clutter.validate(measurement_dim());
  if (!(reduction.prune_threshold >= 0.0) || !std::isfinite(reduction.prune_threshold))
    throw InvalidArgument("reduction.prune_threshold must be finite and >= 0");
  if (!(reduction.merge_threshold >= 0.0)) throw InvalidArgument("reduction.merge_threshold must be >= 0");
  if (reduction.max_components < 1) throw InvalidArgument("reduction.max_components must be >= 1");
  if (!(gating.probability > 0.0 && gating.probability < 1.0))
    throw InvalidArgument("gating.probability must be in (0, 1)");
  if (!(extraction.weight_threshold >= 0.0) || !std::isfinite(extraction.weight_threshold))
    throw InvalidArgument("extraction.weight_threshold must be finite and >= 0");
  if (imf.transition) {
    const auto L = static_cast<Eigen::Index>(measurement.noise.size());
    require_shape(*imf.transition, L, L, "imf.transition");
    if ((imf.transition->array() < 0.0).any()) throw InvalidArgument("imf.transition has a negative entry");
    for (Eigen::Index l = 0; l < L; ++l)
      if (std::abs(imf.transition->row(l).sum() - 1.0) > 1e-6)
        throw InvalidArgument("imf.transition row " + std::to_string(l + 1) + " does not sum to 1");
  }
  if (smc.particles_per_target < 1) throw InvalidArgument("smc.particles_per_target must be >= 1");
  if (smc.max_particles < 1) throw InvalidArgument("smc.max_particles must be >= 1");
}

}  // namespace imfphd
