// Brute-force oracles for core's histogram selections (core/src/select.h): the same order statistics
// as std::nth_element, bit for bit, and a window bound never above the sorted scan's shortest window
// yet within three bins of it, on seeded sets with ties, clusters, outliers and tiny spreads.
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "select.h"

namespace fg {
namespace {

float oracle(std::vector<float> v, std::size_t rank) {
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(rank), v.end());
  return v[rank];
}

void expectSame(const std::vector<float>& v) {
  std::vector<float> tmp;
  const std::size_t n = v.size();
  for (std::size_t lo : {std::size_t(0), n / 20, n / 3, n - 1}) {
    const std::size_t hi = std::max(lo, n - 1 - n / 20);
    const auto [a, b] = detail::orderStatistics(v, lo, hi, tmp);
    EXPECT_EQ(a, oracle(v, lo)) << "n " << n << " rank " << lo;
    EXPECT_EQ(b, oracle(v, hi)) << "n " << n << " rank " << hi;
  }
}

TEST(OrderStatistics, MatchesNthElementOnRandomSets) {
  std::mt19937 g(7);
  for (int trial = 0; trial < 200; ++trial) {
    const std::size_t n = 1 + g() % 1500;
    std::vector<float> v(n);
    switch (trial % 4) {
      case 0: {  // uniform
        std::uniform_real_distribution<float> u(-0.3f, 0.4f);
        for (float& x : v) x = u(g);
        break;
      }
      case 1: {  // heavy ties: a few distinct values
        for (float& x : v) x = 0.01f * float(g() % 5);
        break;
      }
      case 2: {  // a tight cluster and far outliers (most values in one histogram bin)
        std::normal_distribution<float> nd(0.0f, 1e-4f);
        for (float& x : v) x = nd(g);
        v[0] = 50.0f;
        if (n > 1) v[1] = -50.0f;
        break;
      }
      default: {  // values a few ulps apart
        for (float& x : v) x = std::nextafter(1.0f, 2.0f) + float(g() % 3) * 1.2e-7f;
        break;
      }
    }
    expectSame(v);
  }
}

TEST(OrderStatistics, DegenerateSpreads) {
  expectSame({0.25f});
  expectSame(std::vector<float>(37, -1.5f));                      // all equal
  expectSame({1e-40f, 2e-40f, 0.0f, 3e-40f, 1e-40f});             // denormal spread: a float scale overflows
  expectSame({-3e38f, 3e38f, 0.0f, 1.0f, -1.0f, 2e38f, -2e38f});  // the spread itself overflows
}

float shortestWindow(std::vector<float> v, std::size_t keep) {
  std::sort(v.begin(), v.end());
  float best = std::numeric_limits<float>::max();
  for (std::size_t i = 0; i + keep <= v.size(); ++i) best = std::min(best, v[i + keep - 1] - v[i]);
  return best;
}

TEST(ShortestWindowLowerBound, NeverAboveTheShortestWindowAndWithinThreeBins) {
  std::mt19937 g(11);
  for (int trial = 0; trial < 300; ++trial) {
    const std::size_t n = 3 + g() % 1200;
    std::vector<float> v(n);
    if (trial % 3 == 0) {  // a wall seen along its length: uniform over a metre or more
      std::uniform_real_distribution<float> u(-0.6f, 0.6f + 0.01f * float(trial));
      for (float& x : v) x = u(g);
    } else if (trial % 3 == 1) {  // a leg's section and a few stray points far away
      std::normal_distribution<float> nd(0.0f, 0.015f);
      for (float& x : v) x = nd(g);
      for (std::size_t k = 0; k < n / 30; ++k) v[k] = 2.0f + 0.1f * float(k);
    } else {  // heavy ties
      for (float& x : v) x = 0.05f * float(g() % 7);
    }
    const auto mm = std::minmax_element(v.begin(), v.end());
    const float bin = (*mm.second - *mm.first) / 256.0f;
    for (std::size_t keep : {std::size_t(1), n - 4 * (n / 20), n}) {
      const float exact = shortestWindow(v, keep), bound = detail::shortestWindowLowerBound(v, keep);
      EXPECT_LE(bound, exact) << "n " << n << " keep " << keep;
      EXPECT_GE(bound, exact - 3.0f * bin - 1e-4f) << "n " << n << " keep " << keep;
    }
  }
}

TEST(ShortestWindowLowerBound, DegenerateSpreads) {
  EXPECT_EQ(detail::shortestWindowLowerBound({}, 1), 0.0f);
  EXPECT_EQ(detail::shortestWindowLowerBound(std::vector<float>(10, 0.5f), 8), 0.0f);
  EXPECT_EQ(detail::shortestWindowLowerBound({1e-40f, 2e-40f, 3e-40f}, 2), 0.0f);
  EXPECT_EQ(detail::shortestWindowLowerBound({-3e38f, 3e38f, 0.0f}, 2), 0.0f);
}

}  // namespace
}  // namespace fg
