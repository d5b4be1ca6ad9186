// The Gaussian-mixture filters behind the PhdFilter interface, on fixed 4/2 or dynamic sizes.
#include <cmath>
#include <string>

#include "imfphd/core/error.hpp"
#include "imfphd/filters/gm_engine.hpp"
#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/gaussian/gaussian.hpp"
#include "measurement_checks.hpp"

namespace imfphd {
namespace {

template <int NX, int NZ>
class GmFilter final : public GmPhdFilter {
 public:
  GmFilter(FilterKind kind, GmModel<NX, NZ> model, GmUpdateRule rule)
      : kind_(kind), engine_(std::move(model), rule) {}

  FilterKind kind() const override { return kind_; }
  void predict() override { engine_.predict(); }
  void check_measurements(const MeasurementSet& Z) const override {
    require_valid_measurements(Z, engine_.model().H.rows(), "update");
  }
  void update(const MeasurementSet& Z) override {
    check_measurements(Z);
    MeasurementColumns<NZ> columns(engine_.model().H.rows(), Z.cols());
    if (Z.cols() > 0) columns = Z;
    engine_.update(columns);
  }
  void reduce() override { engine_.reduce(); }
  std::vector<TargetEstimate> extract() const override { return engine_.extract(); }
  double expected_target_count() const override { return engine_.total_mass(); }
  std::size_t size() const override { return engine_.components().size(); }
  std::unique_ptr<PhdFilter> clone() const override { return std::make_unique<GmFilter>(*this); }

  std::vector<IntensityComponent> intensity() const override {
    std::vector<IntensityComponent> out;
    out.reserve(engine_.components().size());
    for (const auto& c : engine_.components()) {
      IntensityComponent d;
      d.w = c.w;
      d.m = c.m;
      d.P = c.P;
      d.label = c.label;
      for (const auto& mu : c.models) d.models.push_back({mu.theta, mu.m, mu.P});
      out.push_back(std::move(d));
    }
    return out;
  }

  void set_intensity(const std::vector<IntensityComponent>& components) override {
    std::vector<GmComponent<NX>> in;
    Label next = engine_.next_label();
    for (std::size_t i = 0; i < components.size(); ++i) check_component(components[i], i);
    for (const auto& d : components) {
      GmComponent<NX> c;
      c.w = d.w;
      c.m = d.m;
      c.P = d.P;
      c.label = d.label;
      for (const auto& mu : d.models) c.models.push_back({mu.theta, mu.m, mu.P});
      next = std::max(next, d.label + 1);
      in.push_back(std::move(c));
    }
    for (auto& c : in)
      if (c.label == kNoLabel) c.label = next++;
    engine_.components() = std::move(in);
    engine_.set_next_label(next);
  }

 private:
  // The engine reads a component's per-model moments for every noise model, so they must match.
  void check_component(const IntensityComponent& d, std::size_t i) const {
    const Eigen::Index nx = engine_.model().F.rows();
    const std::string which = "set_intensity: component " + std::to_string(i + 1);
    const auto check_moments = [&](const Vector& m, const Matrix& P, const std::string& what) {
      if (m.size() != nx || P.rows() != nx || P.cols() != nx)
        throw InvalidArgument(what + " must have state dimension " + std::to_string(nx));
      if (!m.allFinite()) throw InvalidArgument(what + " mean is not finite");
      if (!is_symmetric_positive_definite(P))
        throw InvalidArgument(what + " covariance is not symmetric positive definite");
    };
    if (!(d.w >= 0.0) || !std::isfinite(d.w))
      throw InvalidArgument(which + ": weight must be finite and >= 0");
    check_moments(d.m, d.P, which);
    if (d.models.empty()) return;
    const std::size_t L = engine_.model().noise.size();
    if (!engine_.tracks_models())
      throw InvalidArgument(which +
                            ": has per-model moments, which only IMF-GM-PHD (either normaliser) under a "
                            "non-default transition matrix carries");
    if (d.models.size() != L)
      throw InvalidArgument(which + ": has per-model moments for " + std::to_string(d.models.size()) +
                            " of the model's " + std::to_string(L) + " noise components");
    for (std::size_t u = 0; u < L; ++u) {
      const std::string model = which + " model " + std::to_string(u + 1);
      if (!(d.models[u].theta >= 0.0 && d.models[u].theta <= 1.0 + 1e-9))  // a merge's mean may round above 1
        throw InvalidArgument(model + ": theta must be in [0, 1]");
      check_moments(d.models[u].m, d.models[u].P, model);
    }
    // They are model probabilities: (0, 0) fused to a NaN mean a scan later.
    double total = 0.0;
    for (const auto& mu : d.models) total += mu.theta;
    if (!(std::abs(total - 1.0) <= 1e-6))
      throw InvalidArgument(which + ": the models' theta sum to " + format_number(total) + ", not 1");
  }

  FilterKind kind_;
  GmPhdEngine<NX, NZ> engine_;
};

template <int NX, int NZ>
std::unique_ptr<GmPhdFilter> build(FilterKind kind, const TrackingModel& model) {
  const auto full = GmModel<NX, NZ>::from(model);
  const auto& noise = model.measurement.noise;
  switch (kind) {
    case FilterKind::kGmPhdNominal: {
      const auto& c = noise.components[noise.dominant()];
      return std::make_unique<GmFilter<NX, NZ>>(kind, full.with_single_noise({1.0, c.mean, c.covariance}),
                                                GmUpdateRule::kMixture);
    }
    case FilterKind::kGmPhdMatched: {
      const auto c = noise.moment_matched();
      return std::make_unique<GmFilter<NX, NZ>>(kind, full.with_single_noise({1.0, c.mean, c.covariance}),
                                                GmUpdateRule::kMixture);
    }
    case FilterKind::kImfGmPhd:
      return std::make_unique<GmFilter<NX, NZ>>(kind, full, GmUpdateRule::kImf);
    case FilterKind::kImfGmPhdJoint:
      return std::make_unique<GmFilter<NX, NZ>>(kind, full, GmUpdateRule::kImfJoint);
    case FilterKind::kMixtureGmPhd:
      return std::make_unique<GmFilter<NX, NZ>>(kind, full, GmUpdateRule::kMixture);
    case FilterKind::kSmcPhd:
      break;
  }
  throw InvalidArgument("make_gm_filter: " + std::string(filter_name(kind)) +
                        " is not a Gaussian-mixture filter");
}

}  // namespace

std::unique_ptr<GmPhdFilter> make_gm_filter(FilterKind kind, const TrackingModel& model) {
  if (model.state_dim() == 4 && model.measurement_dim() == 2) return build<4, 2>(kind, model);
  return build<Eigen::Dynamic, Eigen::Dynamic>(kind, model);
}

EstimateHistory run_filter(PhdFilter& filter, const MeasurementHistory& measurements) {
  EstimateHistory out;
  out.scans.reserve(measurements.scans.size());
  for (const auto& Z : measurements.scans) out.scans.push_back(filter.step(Z));
  return out;
}

}  // namespace imfphd
