// Names and defaults of the graph's vocabulary (component types, quadrants, Table 5.1), apart from the
// algorithms so that the model file reader links without PCL or OpenCV (the fuzz targets need that).
#include <string>

#include "furnigraph/components.h"
#include "furnigraph/graph.h"

namespace fg {

const char* componentTypeName(ComponentType t) {
  switch (t) {
    case ComponentType::Horizontal: return "horizontal";
    case ComponentType::Vertical: return "vertical";
    case ComponentType::Leg: return "leg";
  }
  return "?";
}

bool parseComponentType(const std::string& name, ComponentType& out) {
  for (ComponentType t : {ComponentType::Horizontal, ComponentType::Vertical, ComponentType::Leg})
    if (name == componentTypeName(t)) {
      out = t;
      return true;
    }
  return false;
}

std::array<FeatureWeights, 3> defaultFeatureWeights() {
  // Table 5.1, as printed: H sums to 1.05 (METHOD.md keeps it; the similarity clamps).
  return {FeatureWeights{0.65f, 0.15f, 0.25f}, FeatureWeights{0.5f, 0.2f, 0.3f}, FeatureWeights{0.5f, 0.2f, 0.3f}};
}

const char* quadrantName(Quadrant q) {
  switch (q) {
    case Quadrant::FrontLeft: return "front_left";
    case Quadrant::FrontRight: return "front_right";
    case Quadrant::BackLeft: return "back_left";
    case Quadrant::BackRight: return "back_right";
  }
  return "?";
}

std::string Subgraph::name() const {
  std::string n;
  for (Quadrant q : quadrants) n += (n.empty() ? "" : "+") + std::string(quadrantName(q));
  return n;
}

}  // namespace fg
