// Similarity of geometric components (thesis §5.1.2, eq. 5.2-5.5) and of furniture graphs
// (§5.2.3, eq. 5.11), as METHOD.md "Similarity" states them, and the one-to-one assignment of
// scene components to model nodes that eq. 5.11 needs.
#pragma once

#include <array>
#include <vector>

#include "furnigraph/graph.h"

namespace fg {

/// One feature's term of eq. 5.2: d(ft, ft') of eq. 5.3-5.5.
struct FeatureDifference {
  float model = 0.0f;   ///< ft: the model's feature (the denominator)
  float scene = 0.0f;   ///< ft': the scene's
  float eps = 0.0f;     ///< ε: the model node's uncertainty
  float delta = 0.0f;   ///< δφ = (|ft - ft'| - ε) / max(|ft|, zero guard), eq. 5.3
  float d = 0.0f;       ///< clamp(δφ, 0, 1), eq. 5.4 / 5.5
  float weight = 0.0f;  ///< w_G of the feature (Table 5.1)
};

struct ComponentSimilarity {
  float s = 0.0f;  ///< 1 - Σ w_i d_i, clamped to [0, 1] (eq. 5.2; Table 5.1's H weights sum to 1.05)
  std::array<FeatureDifference, 3> terms;  ///< height, height_std, area
};

/// Eq. 5.2-5.5 for a scene component against a model node of the same type: `model` and `eps`
/// are the node's features and uncertainties, `w` the feature weights of its type. A model
/// feature below `zero_guard` in magnitude divides by `zero_guard` instead (METHOD.md).
ComponentSimilarity componentSimilarity(const Features& model, const Features& eps, const Features& scene,
                                        const FeatureWeights& w, float zero_guard = 1e-3f);

/// Maximum-gain one-to-one assignment (Hungarian method, O(min(rows, cols)^2 max(rows, cols))): `gain` is rows x cols,
/// row-major, every entry >= 0. Returns, per row, the assigned column or -1 (more rows than
/// columns, or a zero gain: a pair that gains nothing is not a match).
std::vector<int> assignMaxGain(const std::vector<float>& gain, int rows, int cols);

}  // namespace fg
