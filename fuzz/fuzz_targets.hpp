#pragma once
// The bodies of the fuzz targets, shared by the libFuzzer entry points (fuzz/fuzz_*.cpp) and the
// regression test that replays kept crash inputs in the default suite (tests/test_file_robustness.cpp).
// Each body feeds one input to the library and returns normally when the library either accepted it
// and kept its contract or rejected it with one of its documented exceptions. Anything else (a
// crash, a different exception, a broken invariant) ends in fuzz_fail(), which aborts.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "imfphd/core/error.hpp"
#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/io/estimates_csv.hpp"
#include "imfphd/io/measurements_csv.hpp"
#include "imfphd/io/samples_csv.hpp"
#include "imfphd/io/scenario_toml.hpp"
#include "imfphd/io/truth_csv.hpp"
#include "imfphd/sim/scenario.hpp"

namespace imfphd::fuzz {

// The unit test that replays kept inputs defines IMFPHD_FUZZ_THROW, so a broken invariant fails
// the test instead of aborting the test binary.
struct FuzzFailure : std::logic_error {
  using std::logic_error::logic_error;
};

[[noreturn]] inline void fuzz_fail(const char* what) {
#ifdef IMFPHD_FUZZ_THROW
  throw FuzzFailure(std::string("fuzz invariant broken: ") + what);
#else
  std::fprintf(stderr, "fuzz invariant broken: %s\n", what);
  std::abort();
#endif
}

inline void require(bool ok, const char* what) {
  if (!ok) fuzz_fail(what);
}

inline bool finite(const Matrix& a) {
  return a.allFinite();
}

inline bool same(const Matrix& a, const Matrix& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && a == b;
}

// ---- CSV readers --------------------------------------------------------------------------------
// Byte 0 picks the reader, byte 1 the scan count K (1..64); the rest is the file text. An accepted
// file must hold K scans of finite values and survive a write-read round trip unchanged.
inline void csv_one_input(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return;
  const int reader = data[0] % 4;
  const int K = 1 + data[1] % 64;
  const std::string text(reinterpret_cast<const char*>(data + 2), size - 2);
  std::istringstream in(text);
  try {
    switch (reader) {
      case 0: {
        const MeasurementHistory h = read_measurements_csv(in, "fuzz.csv", K);
        require(h.scan_count() == K, "meas: scan count");
        for (const auto& Z : h.scans) require(Z.rows() == 2 && finite(Z), "meas: shape or non-finite");
        std::ostringstream out;
        write_measurements_csv(out, h);
        std::istringstream back(out.str());
        const MeasurementHistory again = read_measurements_csv(back, "round-trip", K);
        for (int k = 1; k <= K; ++k) require(same(again.at(k), h.at(k)), "meas: round trip differs");
        break;
      }
      case 1: {
        const Truth t = read_truth_csv(in, "fuzz.csv", K);
        require(t.scan_count() == K, "truth: scan count");
        for (const auto& scan : t.scans)
          for (const auto& target : scan) require(target.x.size() == 4 && finite(target.x), "truth: state");
        std::ostringstream out;
        write_truth_csv(out, t);
        std::istringstream back(out.str());
        const Truth again = read_truth_csv(back, "round-trip", K);
        for (int k = 1; k <= K; ++k) {
          require(again.at(k).size() == t.at(k).size(), "truth: round trip count");
          for (std::size_t i = 0; i < t.at(k).size(); ++i)
            require(again.at(k)[i].id == t.at(k)[i].id && same(again.at(k)[i].x, t.at(k)[i].x),
                    "truth: round trip");
        }
        break;
      }
      case 2: {
        const EstimateHistory e = read_estimates_csv(in, "fuzz.csv", K);
        require(static_cast<int>(e.scans.size()) == K, "est: scan count");
        for (const auto& scan : e.scans)
          for (const auto& est : scan)
            require(est.x.size() == 4 && finite(est.x) && std::isfinite(est.w), "est: state or weight");
        std::ostringstream out;
        write_estimates_csv(out, e);
        std::istringstream back(out.str());
        const EstimateHistory again = read_estimates_csv(back, "round-trip", K);
        for (std::size_t k = 0; k < e.scans.size(); ++k) {
          require(again.scans[k].size() == e.scans[k].size(), "est: round trip count");
          for (std::size_t i = 0; i < e.scans[k].size(); ++i)
            require(same(again.scans[k][i].x, e.scans[k][i].x) && again.scans[k][i].w == e.scans[k][i].w &&
                        again.scans[k][i].label == e.scans[k][i].label,
                    "est: round trip");
        }
        break;
      }
      default: {
        const Matrix s = read_samples_csv(in, "fuzz.csv");
        require(s.rows() > 0 && s.cols() > 0 && finite(s), "samples: empty or non-finite");
        break;
      }
    }
  } catch (const ParseError& e) {
    require(e.where().file == "fuzz.csv" || e.where().file == "round-trip", "ParseError without file");
    require(e.where().line >= 1 && e.where().column >= 1, "ParseError without line and column");
    require(e.where().file != "round-trip", "written file does not read back");
  } catch (const InvalidArgument&) {
  } catch (const std::runtime_error&) {
  }
}

// ---- Scenario TOML ------------------------------------------------------------------------------
// An accepted document must be a valid scenario whose written form reads back to the same text.
inline void scenario_toml_one_input(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  Scenario s;
  try {
    s = parse_scenario_toml(text, "fuzz.toml");
  } catch (const ParseError& e) {
    require(e.where().file == "fuzz.toml", "ParseError without file");
    return;
  } catch (const InvalidArgument&) {
    return;
  }
  try {
    s.validate();
  } catch (const std::exception&) {
    fuzz_fail("accepted scenario does not validate");
  }
  const std::string written = scenario_to_toml(s);
  try {
    const Scenario again = parse_scenario_toml(written, "written.toml");
    require(scenario_to_toml(again) == written, "scenario round trip changes the text");
  } catch (const FuzzFailure&) {
    throw;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz_fail("written scenario does not parse back");
  }
}

// ---- One filter scan on arbitrary measurements --------------------------------------------------
// Measurement coordinates decoded from the bytes: mostly inside the paper's region, but also
// extreme doubles (huge, tiny, subnormal, negative zero) and raw bit patterns that are finite.
class ByteSource {
 public:
  ByteSource(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  bool empty() const { return pos_ >= size_; }
  std::uint8_t byte() { return pos_ < size_ ? data_[pos_++] : 0; }
  std::uint64_t bytes(int n) {
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v = (v << 8) | byte();
    return v;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

inline double decode_coordinate(ByteSource& in) {
  static constexpr double kExtremes[] = {0.0,
                                         -0.0,
                                         1e-300,
                                         -1e-300,
                                         std::numeric_limits<double>::denorm_min(),
                                         std::numeric_limits<double>::min(),
                                         std::numeric_limits<double>::max(),
                                         std::numeric_limits<double>::lowest(),
                                         1e9,
                                         -1e9,
                                         1e154,
                                         1e300,
                                         200.0,
                                         20.0,
                                         100.0,
                                         180.0};
  const std::uint8_t tag = in.byte();
  switch (tag % 4) {
    case 0:
    case 1:  // inside the paper's 200 x 200 region, on a 1/256 grid
      return static_cast<double>(in.bytes(2)) / 256.0 - 28.0;
    case 2:
      return kExtremes[(tag >> 2) % std::size(kExtremes)];
    default: {
      const std::uint64_t bits = in.bytes(8);
      double v = 0.0;
      std::memcpy(&v, &bits, sizeof v);
      // Readers never hand non-finite measurements to a filter, so neither do we.
      return std::isfinite(v) ? v : 0.0;
    }
  }
}

inline void check_gm_filter(const GmPhdFilter& filter, std::size_t cap) {
  require(std::isfinite(filter.expected_target_count()), "expected target count not finite");
  const auto components = filter.intensity();
  require(components.size() <= cap, "more components than J_max");
  for (const auto& c : components) {
    require(std::isfinite(c.w) && c.w >= 0.0, "weight NaN, infinite or negative");
    require(finite(c.m) && finite(c.P), "mean or covariance not finite");
    for (Eigen::Index i = 0; i < c.P.rows(); ++i)
      require(c.P(i, i) > 0.0, "covariance diagonal not positive");
  }
  for (const auto& e : filter.extract()) require(finite(e.x) && std::isfinite(e.w), "estimate not finite");
}

// Byte 0: number of scans (1..4); per scan one count byte (0..31) then coordinates.
inline void filter_scan_one_input(const std::uint8_t* data, std::size_t size) {
  static const Scenario scenario = paper_scenario();
  static const auto imf = make_gm_filter(FilterKind::kImfGmPhd, scenario.model);
  static const auto matched = make_gm_filter(FilterKind::kGmPhdMatched, scenario.model);
  ByteSource in(data, size);
  const int scans = 1 + in.byte() % 4;
  std::vector<MeasurementSet> Z;
  for (int k = 0; k < scans; ++k) {
    const int count = in.byte() % 32;
    MeasurementSet scan(2, count);
    for (int j = 0; j < count; ++j) {
      scan(0, j) = decode_coordinate(in);
      scan(1, j) = decode_coordinate(in);
    }
    Z.push_back(std::move(scan));
  }
  const std::size_t cap = scenario.model.reduction.max_components;
  for (const GmPhdFilter* prototype : {imf.get(), matched.get()}) {
    // Start each input from the same filter state (a copy), so inputs do not depend on each other.
    std::unique_ptr<PhdFilter> copy = prototype->clone();
    auto* filter = dynamic_cast<GmPhdFilter*>(copy.get());
    require(filter != nullptr, "clone of a GM filter is not a GM filter");
    for (const auto& scan : Z) {
      filter->step(scan);
      check_gm_filter(*filter, cap);
    }
  }
}

}  // namespace imfphd::fuzz
