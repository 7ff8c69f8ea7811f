// Component similarity (thesis eq. 5.2-5.5) and the assignment behind graph similarity (eq. 5.11).
#include "furnigraph/similarity.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace fg {

ComponentSimilarity componentSimilarity(const Features& model, const Features& eps, const Features& scene,
                                        const FeatureWeights& w, float zero_guard) {
  ComponentSimilarity r;
  const float m[3] = {model.height, model.height_std, model.area};
  const float e[3] = {eps.height, eps.height_std, eps.area};
  const float sc[3] = {scene.height, scene.height_std, scene.area};
  const float wt[3] = {w.height, w.height_std, w.area};
  double sum = 0.0;
  for (int i = 0; i < 3; ++i) {
    FeatureDifference& t = r.terms[std::size_t(i)];
    t.model = m[i], t.scene = sc[i], t.eps = e[i], t.weight = wt[i];
    // Eq. 5.3: the model's feature is the denominator; METHOD.md guards it near zero.
    const float denom = std::max(std::abs(m[i]), zero_guard);
    t.delta = (std::abs(m[i] - sc[i]) - e[i]) / denom;
    // Eq. 5.5: d = max(min(δφ, 1), 0). A NaN feature is as different as can be.
    t.d = std::isfinite(t.delta) ? std::clamp(t.delta, 0.0f, 1.0f) : 1.0f;
    sum += double(wt[i]) * double(t.d);
  }
  // Eq. 5.2, clamped: Table 5.1's H weights sum to 1.05 (METHOD.md keeps them as printed).
  r.s = float(std::clamp(1.0 - sum, 0.0, 1.0));
  return r;
}

namespace {

/// The Hungarian method (potentials and augmenting paths) for n <= m: every row gets a column of
/// cost(r, c) = top - gain, so the total gain is maximal. O(n^2 m). Returns the column per row.
std::vector<int> assignRows(const std::vector<float>& gain, int n, int m, bool transposed) {
  float top = 0.0f;
  for (float g : gain) top = std::max(top, g);
  auto cost = [&](int r, int c) -> double {
    const float g = transposed ? gain[std::size_t(c) * std::size_t(n) + std::size_t(r)]
                               : gain[std::size_t(r) * std::size_t(m) + std::size_t(c)];
    return double(top) - double(g);
  };
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(std::size_t(n) + 1, 0.0), v(std::size_t(m) + 1, 0.0);
  std::vector<int> p(std::size_t(m) + 1, 0), way(std::size_t(m) + 1, 0);  // 1-based; column 0 is the virtual start
  std::vector<double> minv(std::size_t(m) + 1);
  std::vector<char> used(std::size_t(m) + 1);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[std::size_t(j0)] = 1;
      const int i0 = p[std::size_t(j0)];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[std::size_t(j)]) continue;
        const double cur = cost(i0 - 1, j - 1) - u[std::size_t(i0)] - v[std::size_t(j)];
        if (cur < minv[std::size_t(j)]) minv[std::size_t(j)] = cur, way[std::size_t(j)] = j0;
        if (minv[std::size_t(j)] < delta) delta = minv[std::size_t(j)], j1 = j;
      }
      for (int j = 0; j <= m; ++j) {
        if (used[std::size_t(j)]) {
          u[std::size_t(p[std::size_t(j)])] += delta;
          v[std::size_t(j)] -= delta;
        } else {
          minv[std::size_t(j)] -= delta;
        }
      }
      j0 = j1;
    } while (p[std::size_t(j0)] != 0);
    do {
      const int j1 = way[std::size_t(j0)];
      p[std::size_t(j0)] = p[std::size_t(j1)];
      j0 = j1;
    } while (j0);
  }
  std::vector<int> col(std::size_t(n), -1);
  for (int j = 1; j <= m; ++j)
    if (p[std::size_t(j)] > 0) col[std::size_t(p[std::size_t(j)] - 1)] = j - 1;
  return col;
}

}  // namespace

std::vector<int> assignMaxGain(const std::vector<float>& gain, int rows, int cols) {
  std::vector<int> out(std::size_t(std::max(rows, 0)), -1);
  if (rows <= 0 || cols <= 0) return out;
  // The smaller side is assigned to the larger: O(min^2 max), so a model's few nodes of a type
  // against a scene's many components (or the other way round) stays cheap.
  if (rows <= cols) {
    const std::vector<int> col = assignRows(gain, rows, cols, false);
    for (int r = 0; r < rows; ++r) out[std::size_t(r)] = col[std::size_t(r)];
  } else {
    const std::vector<int> row = assignRows(gain, cols, rows, true);
    for (int c = 0; c < cols; ++c) out[std::size_t(row[std::size_t(c)])] = c;
  }
  for (int r = 0; r < rows; ++r)
    if (const int c = out[std::size_t(r)];
        c >= 0 && !(gain[std::size_t(r) * std::size_t(cols) + std::size_t(c)] > 0.0f))
      out[std::size_t(r)] = -1;
  return out;
}

}  // namespace fg
