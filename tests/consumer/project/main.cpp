#include <cstdio>

#include <furnigraph/error.h>
#include <furnigraph/io.h>
#include <furnigraph/level.h>
#include <furnigraph/version.h>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  try {
    fg::Cloud cloud = fg::loadCloud(argv[1]);
    const fg::LevelResult r = fg::levelCloud(cloud);
    std::printf("furnigraph %s: %zu points, %s\n", FURNIGRAPH_VERSION, cloud.size(), r.summary.c_str());
    return r.levelled || r.was_level ? 0 : 1;
  } catch (const fg::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
}
