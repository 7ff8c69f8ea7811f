// libFuzzer target: the PCD and PLY readers on arbitrary bytes (docs/RELIABILITY.md "Fuzzing").
// Built as fuzz_pcd (FG_FUZZ_PLY=0) and fuzz_ply (FG_FUZZ_PLY=1). Every input must either parse into
// a cloud that keeps the readers' promises (grid size, array sizes, no infinite coordinate, enough
// finite points) or be refused with an InputError; anything else (a crash, another exception, a
// sanitizer report, more than the memory limit) is a bug.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "furnigraph/error.h"
#include "furnigraph/io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  fg::LoadOptions options;
  options.max_points = 1'000'000;  // the fuzzer's memory limit, not the tool's (20 million)
  try {
#if FG_FUZZ_PLY
    const fg::Cloud cloud = fg::parsePly(bytes, "fuzz.ply", options);
#else
    const fg::Cloud cloud = fg::parsePcd(bytes, "fuzz.pcd", options);
#endif
    if (std::size_t(cloud.width) * cloud.height != cloud.size()) std::abort();
    if (cloud.size() > options.max_points) std::abort();
    if (!cloud.rgb.empty() && cloud.rgb.size() != cloud.size()) std::abort();
    if (!cloud.label.empty() && cloud.label.size() != cloud.size()) std::abort();
    std::size_t finite = 0;
    for (const auto& p : cloud.points) {
      if (std::isinf(p.x()) || std::isinf(p.y()) || std::isinf(p.z())) std::abort();
      finite += p.allFinite();
    }
    if (finite < options.min_finite_points) std::abort();
    if (!cloud.viewpoint.translation.allFinite() || !cloud.viewpoint.rotation.coeffs().allFinite()) std::abort();
    (void)fg::geometryProblem(cloud);  // the check every command runs next
  } catch (const fg::InputError&) {
    // refused: what bad input must get
  }
  return 0;
}
