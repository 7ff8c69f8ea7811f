// Histogram selections for the extraction's leg test (core/src/extract/): exact order statistics, and a
// lower bound on the shortest window holding a given number of values. Internal to core; tested
// against std::nth_element and a sorted scan in tests/core/test_select.cpp.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace fg::detail {

/// The lo-th and hi-th smallest of `a` (0-based ranks, lo <= hi < a.size()), exactly as two
/// std::nth_element calls would give them, in about three passes: a 256-bin histogram between the
/// minimum and the maximum (the bin index is monotone in the value), then a selection among the
/// few values of the two bins that hold those ranks. `tmp` is scratch space.
inline std::pair<float, float> orderStatistics(const std::vector<float>& a, std::size_t lo, std::size_t hi,
                                               std::vector<float>& tmp) {
  const auto mm = std::minmax_element(a.begin(), a.end());
  const float mn = *mm.first, mx = *mm.second;
  if (!(mx > mn)) return {mn, mn};
  constexpr int kBins = 256;
  const float scale = float(kBins) / (mx - mn);
  if (!std::isfinite(mx - mn) || !std::isfinite(scale) ||
      !(scale > 0)) {  // a spread a float scale cannot hold: select on a copy
    tmp = a;
    std::nth_element(tmp.begin(), tmp.begin() + std::ptrdiff_t(lo), tmp.end());
    const float x_lo = tmp[lo];
    std::nth_element(tmp.begin(), tmp.begin() + std::ptrdiff_t(hi), tmp.end());
    return {x_lo, tmp[hi]};
  }
  auto binOf = [&](float x) { return std::min(kBins - 1, int((x - mn) * scale)); };
  std::array<std::uint32_t, kBins + 1> cum{};
  for (float x : a) ++cum[std::size_t(binOf(x)) + 1];
  for (int b = 0; b < kBins; ++b) cum[std::size_t(b) + 1] += cum[std::size_t(b)];
  auto select = [&](std::size_t rank) {
    int b = 0;
    while (cum[std::size_t(b) + 1] <= rank) ++b;
    tmp.clear();
    for (float x : a)
      if (binOf(x) == b) tmp.push_back(x);
    const std::size_t r = rank - cum[std::size_t(b)];
    std::nth_element(tmp.begin(), tmp.begin() + std::ptrdiff_t(r), tmp.end());
    return tmp[r];
  };
  const float x_lo = select(lo);
  return {x_lo, select(hi)};
}

/// A lower bound on the length of the shortest interval that holds `keep` of the values of `a`
/// (1 <= keep <= a.size()), in two passes: the shortest run of bins i..j of a 256-bin histogram
/// holding `keep` values spans at least j - i - 1 whole bins (less a margin for float rounding).
/// Exact enough to reject a wall at a glance; 0 when the spread is too small to tell.
inline float shortestWindowLowerBound(const std::vector<float>& a, std::size_t keep) {
  if (a.empty() || keep == 0) return 0.0f;
  const auto mm = std::minmax_element(a.begin(), a.end());
  const float mn = *mm.first, mx = *mm.second;
  if (!(mx > mn) || !std::isfinite(mx - mn)) return 0.0f;
  constexpr int kBins = 256;
  const float width = (mx - mn) / float(kBins), scale = float(kBins) / (mx - mn);
  if (!std::isfinite(scale)) return 0.0f;
  std::array<std::uint32_t, kBins> count{};
  for (float x : a) ++count[std::size_t(std::min(kBins - 1, int((x - mn) * scale)))];
  int shortest = kBins;
  std::size_t held = 0;  // values in bins i..j
  for (int i = 0, j = -1; i < kBins; held -= count[std::size_t(i++)]) {
    while (held < keep && j + 1 < kBins) held += count[std::size_t(++j)];
    if (held < keep) break;
    shortest = std::min(shortest, j - i + 1);
  }
  return std::max(0.0f, float(shortest - 2) * width * (1.0f - 1e-4f) - 1e-5f);
}

}  // namespace fg::detail
