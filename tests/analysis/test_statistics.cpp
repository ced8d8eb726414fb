// Ensemble statistics: summaries on hand-computed data, histograms that count
// every sample once, and maximum-likelihood fits that recover the parameters
// of synthetic samples with standard errors of the right size.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <vector>

#include "jamode/analysis/statistics.hpp"
#include "jamode/core/error.hpp"
#include "jamode/core/random.hpp"

using namespace jamode;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

/// Box-Muller on the portable generator (1 - u lies in (0, 1], so the log is finite).
std::vector<double> gaussian_sample(std::size_t n, double mean, double sd, std::uint64_t seed) {
  Random rng(seed);
  std::vector<double> x(n);
  for (auto& v : x)
    v = mean + sd * std::sqrt(-2.0 * std::log(1.0 - rng.uniform())) * std::cos(2.0 * M_PI * rng.uniform());
  return x;
}

/// Inverse-CDF draws x = lambda (-ln u)^(1/k) with u in (0, 1).
std::vector<double> weibull_sample(std::size_t n, double lambda, double k, std::uint64_t seed) {
  Random rng(seed);
  std::vector<double> x(n);
  for (auto& v : x) {
    double u = 1.0;
    while (u == 1.0) u = 1.0 - rng.uniform();  // (0, 1); u = 1 would give x = 0
    v = lambda * std::pow(-std::log(u), 1.0 / k);
  }
  return x;
}

/// The Weibull log-likelihood written out independently of the fit.
double weibull_log_likelihood(const std::vector<double>& x, double lambda, double k) {
  double s = 0.0;
  for (double v : x)
    s += std::log(k / lambda) + (k - 1.0) * std::log(v / lambda) - std::pow(v / lambda, k);
  return s;
}

double spread(const std::vector<double>& v) {
  double m = 0.0;
  for (double a : v) m += a;
  m /= static_cast<double>(v.size());
  double s = 0.0;
  for (double a : v) s += (a - m) * (a - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

double average(const std::vector<double>& v) {
  double m = 0.0;
  for (double a : v) m += a;
  return m / static_cast<double>(v.size());
}

}  // namespace

TEST_CASE("summary of a hand-computed sample", "[analysis][statistics]") {
  // {1, 2, 3, 4}: mean 2.5, squared deviations 2.25 + 0.25 + 0.25 + 2.25 = 5.
  const SampleSummary s = summarize({1.0, 2.0, 3.0, 4.0});
  CHECK(s.n == 4);
  CHECK_THAT(s.mean, WithinRel(2.5, 1e-15));
  CHECK_THAT(s.sd, WithinRel(std::sqrt(5.0 / 3.0), 1e-15));
  CHECK_THAT(s.se, WithinRel(std::sqrt(5.0 / 3.0) / 2.0, 1e-15));
  CHECK(s.min == 1.0);
  CHECK(s.max == 4.0);
  // A large common offset must not cancel the spread (two-pass sums).
  const SampleSummary shifted = summarize({1e9 + 1.0, 1e9 + 2.0, 1e9 + 3.0, 1e9 + 4.0});
  CHECK_THAT(shifted.sd, WithinRel(std::sqrt(5.0 / 3.0), 1e-9));

  const SampleSummary one = summarize({7.0});
  CHECK(one.mean == 7.0);
  CHECK(std::isnan(one.sd));
  CHECK(std::isnan(summarize({}).mean));
  CHECK_THROWS_AS(summarize({1.0, NAN}), ConfigError);
}

TEST_CASE("histograms count every sample exactly once", "[analysis][statistics]") {
  std::vector<double> x = gaussian_sample(1000, 0.0, 1.0, 11);
  x.push_back(0.0);
  x.push_back(-0.0);

  // A range narrower than the data: the tails go to below / above.
  const Histogram lin = linear_histogram(x, -1.0, 1.5, 7);
  CHECK(lin.total() == x.size());
  CHECK(lin.below > 0);
  CHECK(lin.above > 0);
  CHECK(lin.edges.size() == 8);
  CHECK(lin.edges.back() == 1.5);

  const Histogram full = linear_histogram(x, 13);
  CHECK(full.total() == x.size());
  CHECK(full.below + full.above == 0);
  double integral = 0.0;
  for (std::size_t k = 0; k < full.bins(); ++k)
    integral += full.density(k) * (full.edges[k + 1] - full.edges[k]);
  CHECK_THAT(integral, WithinRel(1.0, 1e-12));

  // Log bins: zeros and negatives are below the range.
  std::size_t non_positive = 0;
  for (double v : x) non_positive += v <= 0.0;
  const Histogram lg = log_histogram(x, 1e-2, 10.0, 9);
  CHECK(lg.total() == x.size());
  CHECK(lg.below >= non_positive);
  CHECK_THAT(lg.edges[3] / lg.edges[0], WithinRel(10.0, 1e-12));  // 3 bins per decade

  const Histogram dec = log_histogram_decades(x, 4);
  CHECK(dec.total() == x.size());
  CHECK(dec.below == non_positive);
  CHECK(dec.above == 0);
  CHECK(dec.bins() % 4 == 0);
}

TEST_CASE("histogram bins: the lower edge is in, the upper end goes to the last bin",
          "[analysis][statistics]") {
  // Bins [0,1) [1,2) [2,3) [3,4]: 0 and 0.5 in the first, 4 in the last.
  const Histogram h = linear_histogram({0.0, 0.5, 1.0, 2.0, 4.0}, 0.0, 4.0, 4);
  CHECK(h.counts == std::vector<std::size_t>{2, 1, 1, 1});
  const Histogram g = log_histogram({1.0, 5.0, 10.0, 100.0, 0.5}, 1.0, 100.0, 2);
  CHECK(g.counts == std::vector<std::size_t>{2, 2});
  CHECK(g.below == 1);
  CHECK_THROWS_AS(linear_histogram({1.0}, 1.0, 1.0, 3), ConfigError);
  CHECK_THROWS_AS(log_histogram({1.0}, 0.0, 1.0, 3), ConfigError);
  CHECK_THROWS_AS(linear_histogram({1.0}, 0.0, 1.0, 0), ConfigError);
}

TEST_CASE("Gaussian fit recovers mean and sd within 3 standard errors",
          "[analysis][statistics]") {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const GaussianFit f = fit_gaussian(gaussian_sample(2000, 0.3, 0.1, seed));
    INFO("seed " << seed << ": mean " << f.mean << " +- " << f.mean_se << ", sd " << f.sd
                 << " +- " << f.sd_se);
    CHECK(f.n == 2000);
    CHECK(std::fabs(f.mean - 0.3) < 3 * f.mean_se);
    CHECK(std::fabs(f.sd - 0.1) < 3 * f.sd_se);
    CHECK_THAT(f.pdf(f.mean), WithinRel(1.0 / (f.sd * std::sqrt(2.0 * M_PI)), 1e-12));
  }
}

TEST_CASE("Weibull fit recovers scale and shape within 3 standard errors",
          "[analysis][statistics]") {
  // Shapes on both sides of 1 (the paper's Sigma_hat_xy fits are ~2-4) and
  // scales far from 1, where an unscaled x^k would over- or underflow.
  struct Case {
    double lambda, k;
  };
  for (const Case c : {Case{0.25, 2.5}, Case{1.0, 0.7}, Case{3e-7, 12.0}, Case{4e5, 1.3}}) {
    for (std::uint64_t seed : {5u, 6u}) {
      const std::vector<double> x = weibull_sample(2000, c.lambda, c.k, seed);
      const WeibullFit f = fit_weibull(x);
      INFO("lambda " << c.lambda << ", k " << c.k << ", seed " << seed << ": fit lambda "
                     << f.scale << " +- " << f.scale_se << ", k " << f.shape << " +- "
                     << f.shape_se << " (" << f.iterations << " iterations)");
      CHECK(std::fabs(f.scale - c.lambda) < 3 * f.scale_se);
      CHECK(std::fabs(f.shape - c.k) < 3 * f.shape_se);
      CHECK(f.iterations < 50);
      // The estimate is a maximum of the independently written likelihood:
      // steps of 0.1 standard error lower it.
      const double best = weibull_log_likelihood(x, f.scale, f.shape);
      CHECK_THAT(f.log_likelihood, WithinRel(best, 1e-10));
      for (double dl : {-0.1, 0.1})
        for (double dk : {-0.1, 0.0, 0.1})
          CHECK(weibull_log_likelihood(x, f.scale + dl * f.scale_se, f.shape + dk * f.shape_se) < best);
    }
  }
}

TEST_CASE("reported standard errors match the spread of the estimates over seeds",
          "[analysis][statistics]") {
  // 200 replicas of n = 200: the spread is known to about 5% (one sigma) and
  // the asymptotic standard errors are good to a few % at this n, so a factor
  // 1.25 is over 4 sigma and still catches a sqrt(2) or a 1/n-vs-1/(n-1) slip.
  constexpr int replicas = 200;
  constexpr std::size_t n = 200;
  std::vector<double> mean, sd, mean_se, sd_se, lambda, k, lambda_se, k_se;
  for (int r = 0; r < replicas; ++r) {
    const auto seed = static_cast<std::uint64_t>(1000 + r);
    const GaussianFit g = fit_gaussian(gaussian_sample(n, -1.0, 0.5, seed));
    mean.push_back(g.mean);
    sd.push_back(g.sd);
    mean_se.push_back(g.mean_se);
    sd_se.push_back(g.sd_se);
    const WeibullFit w = fit_weibull(weibull_sample(n, 0.2, 3.0, seed));
    lambda.push_back(w.scale);
    k.push_back(w.shape);
    lambda_se.push_back(w.scale_se);
    k_se.push_back(w.shape_se);
  }
  const auto ratio = [](const std::vector<double>& est, const std::vector<double>& se) {
    return spread(est) / average(se);
  };
  INFO("spread / se: mean " << ratio(mean, mean_se) << ", sd " << ratio(sd, sd_se) << ", lambda "
                            << ratio(lambda, lambda_se) << ", k " << ratio(k, k_se));
  for (double q : {ratio(mean, mean_se), ratio(sd, sd_se), ratio(lambda, lambda_se), ratio(k, k_se)}) {
    CHECK(q > 1 / 1.25);
    CHECK(q < 1.25);
  }
}

TEST_CASE("fits refuse too few - equal - non-finite or non-positive samples",
          "[analysis][statistics]") {
  CHECK_THROWS_WITH(fit_weibull({0.5}), Contains("at least 2") && Contains("got 1"));
  CHECK_THROWS_AS(fit_weibull({}), ConfigError);
  CHECK_THROWS_WITH(fit_weibull({0.5, 0.0, 0.2}), Contains("> 0") && Contains("sample 1"));
  CHECK_THROWS_WITH(fit_weibull({0.5, -0.1}), Contains("> 0") && Contains("-0.1"));
  CHECK_THROWS_WITH(fit_weibull({0.5, 0.5, 0.5}), Contains("equal"));
  CHECK_THROWS_AS(fit_weibull({0.5, INFINITY}), ConfigError);
  CHECK_THROWS_WITH(fit_gaussian({1.0}), Contains("at least 2"));
  CHECK_THROWS_WITH(fit_gaussian({2.0, 2.0}), Contains("equal"));
  CHECK_THROWS_AS(fit_gaussian({1.0, NAN}), ConfigError);
  // Two distinct values are enough for both fits.
  CHECK_NOTHROW(fit_weibull({0.5, 0.7}));
  CHECK_NOTHROW(fit_gaussian({0.5, 0.7}));
}
