// libFuzzer target: the depth-image reader on arbitrary bytes (docs/RELIABILITY.md "Fuzzing").
// Every input is either refused with an InputError or decoded into an organized cloud of the image's
// size, within the point limit, with no infinite coordinate. The size is checked from the header
// before anything is allocated: the fuzzer's 2 GiB memory limit catches a header that slips through.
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
  options.max_points = 1'000'000;
  try {
    const fg::Cloud cloud = fg::parseDepthImage(bytes, "fuzz.png", {}, {}, options);
    if (std::size_t(cloud.width) * cloud.height != cloud.size() || cloud.size() > options.max_points) std::abort();
    for (const auto& p : cloud.points)
      if (std::isinf(p.x()) || std::isinf(p.y()) || std::isinf(p.z())) std::abort();
  } catch (const fg::InputError&) {
    // refused: what bad input must get
  }
  return 0;
}
