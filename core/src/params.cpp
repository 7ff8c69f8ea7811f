#include <cmath>
#include <sstream>

#include "furnigraph/error.h"
#include "furnigraph/params.h"

namespace fg {

void validateParams(const std::vector<ParamSpec>& specs, const void* params) {
  for (const auto& s : specs) {
    const double v = s.get(params);
    if (!std::isfinite(v) || !s.inRange(v)) {
      std::ostringstream os;
      os << "value " << v << " is out of range [" << s.min_value << ", " << s.max_value << "]";
      if (!s.unit.empty()) os << ' ' << s.unit;
      throw InputError("--" + s.name, os.str());
    }
  }
}

}  // namespace fg
