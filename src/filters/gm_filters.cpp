// The Gaussian-mixture filters behind the PhdFilter interface, on fixed 4/2 or dynamic sizes.
#include "imfphd/core/error.hpp"
#include "imfphd/filters/gm_engine.hpp"
#include "imfphd/filters/phd_filter.hpp"
#include "measurement_checks.hpp"

namespace imfphd {
namespace {

template <int NX, int NZ>
class GmFilter final : public GmPhdFilter {
 public:
  GmFilter(FilterKind kind, GmModel<NX, NZ> model, GmUpdateRule rule) : kind_(kind), engine_(std::move(model), rule) {}

  FilterKind kind() const override { return kind_; }
  void predict() override { engine_.predict(); }
  void update(const MeasurementSet& Z) override {
    require_valid_measurements(Z, engine_.model().H.rows(), "update");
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
    for (const auto& d : components) {
      if (d.m.size() != engine_.model().F.rows() || d.P.rows() != d.m.size() || d.P.cols() != d.m.size())
        throw InvalidArgument("set_intensity: component has the wrong state dimension");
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
    case FilterKind::kMixtureGmPhd:
      return std::make_unique<GmFilter<NX, NZ>>(kind, full, GmUpdateRule::kMixture);
    case FilterKind::kSmcPhd:
      break;
  }
  throw InvalidArgument("make_gm_filter: " + std::string(filter_name(kind)) + " is not a Gaussian-mixture filter");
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
