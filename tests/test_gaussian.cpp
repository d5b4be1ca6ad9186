// The Gaussian density and the mixture's helpers refuse what they cannot evaluate: sizes that do
// not match (read past the vectors, they returned garbage) and a mixture without components.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "imfphd/core/error.hpp"
#include "imfphd/gaussian/gaussian.hpp"
#include "imfphd/gaussian/gaussian_mixture.hpp"

namespace imfphd {
namespace {

TEST(LogGaussianPdf, IsTheDensityAndRefusesSizesThatDoNotMatch) {
  const Vector x{{1.0, -2.0}};
  const Vector mean{{0.0, 0.0}};
  const Matrix cov = Matrix::Identity(2, 2) * 4.0;
  // log N = -log(2 pi) - log det / 2 - |x|^2 / (2 4), det = 16.
  EXPECT_NEAR(log_gaussian_pdf(x, mean, cov), -std::log(2.0 * std::numbers::pi) - std::log(4.0) - 5.0 / 8.0,
              1e-14);
  EXPECT_THROW(log_gaussian_pdf(Vector{{1.0}}, mean, cov), InvalidArgument);
  EXPECT_THROW(log_gaussian_pdf(x, Vector{{0.0, 0.0, 0.0}}, cov), InvalidArgument);
  EXPECT_THROW(log_gaussian_pdf(x, mean, Matrix::Identity(3, 3)), InvalidArgument);
  EXPECT_THROW(log_gaussian_pdf(x, mean, Matrix::Identity(2, 3)), InvalidArgument);

  const GaussianMixture mixture = GaussianMixture::single(mean, cov);
  EXPECT_DOUBLE_EQ(mixture.log_pdf(x), log_gaussian_pdf(x, mean, cov));
  EXPECT_THROW(mixture.log_pdf(Vector{{1.0, 2.0, 3.0}}), InvalidArgument);
}

TEST(GaussianMixture, AMixtureWithoutComponentsHasNoDominantOneNorDensity) {
  const GaussianMixture empty;
  EXPECT_THROW(empty.dominant(), InvalidArgument);
  EXPECT_THROW(empty.moment_matched(), InvalidArgument);
  EXPECT_THROW(empty.log_pdf(Vector{{0.0, 0.0}}), InvalidArgument);
}

}  // namespace
}  // namespace imfphd
