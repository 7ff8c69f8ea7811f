// furnigraph-bench: the project's code and the baselines side by side on the same frames.
//   furnigraph-bench extract [--scenes N] [--repeat N] [--ours-only]   extraction vs PCL
//   furnigraph-bench author [--repeat N] [--sets N] [--ours-only] [--misses] [--param NAME=VALUE]... [--class NAME]...
//                                                                       authoring pipeline, ours vs PCL ICP
//   furnigraph-bench detect [--scenes N] [--repeat N]                  detection per frame, 6 / 50 / 200 models
//   furnigraph-bench sim [Google Benchmark flags]                       simulator render time
//   furnigraph-bench                                                    everything
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>

#include <benchmark/benchmark.h>

#include "bench_common.h"
#include "furnigraph/components.h"

int main(int argc, char** argv) {
  fg::setImageThreads(1);  // single-threaded, ours and the baselines alike
  const std::string what = argc > 1 && argv[1][0] != '-' ? argv[1] : "all";
  for (int i = 1; i < argc; ++i)
    if (what != "sim" && (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h"))) {
      std::printf(
          "furnigraph-bench: our code and the baselines side by side (docs/PERFORMANCE.md)\n"
          "  furnigraph-bench extract [--scenes N] [--repeat N] [--ours-only]   extraction vs PCL\n"
          "  furnigraph-bench author [--repeat N] [--sets N] [--ours-only] [--misses] [--param NAME=VALUE]...\n"
          "                           [--class NAME]...\n"
          "                                                                     authoring, ours vs PCL ICP\n"
          "                                         (--sets: N sets of noisy views per class, other seeds;\n"
          "                                          --misses: list every view that misses the goal;\n"
          "                                          --param: one of our registration, segment or author\n"
          "                                          parameters, as the CLI names it, e.g. global-rounds=2)\n"
          "  furnigraph-bench detect [--scenes N] [--repeat N]                  detection per frame, 6/50/200 models\n"
          "  furnigraph-bench sim [Google Benchmark flags]                       simulator render time\n");
      return 0;
    }
  if (what == "extract" || what == "all") {
    fgbench::Options o;
    for (int i = 2; i < argc; ++i) {
      if (!std::strcmp(argv[i], "--scenes") && i + 1 < argc)
        o.scenes = std::atoi(argv[++i]);
      else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc)
        o.repeat = std::atoi(argv[++i]);
      else if (!std::strcmp(argv[i], "--ours-only"))
        o.ours_only = true;
    }
    const int rc = fgbench::runExtractBenchmark(o);
    if (what == "extract" || rc) return rc;
  }
  if (what == "author") {
    fgbench::Options o;
    o.repeat = 1;
    for (int i = 2; i < argc; ++i) {
      if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc)
        o.repeat = std::atoi(argv[++i]);
      else if (!std::strcmp(argv[i], "--sets") && i + 1 < argc)
        o.sets = std::max(1, std::atoi(argv[++i]));
      else if (!std::strcmp(argv[i], "--ours-only"))
        o.ours_only = true;
      else if (!std::strcmp(argv[i], "--misses"))
        o.misses = true;
      else if (!std::strcmp(argv[i], "--param") && i + 1 < argc)
        o.params.push_back(argv[++i]);
      else if (!std::strcmp(argv[i], "--class") && i + 1 < argc)
        o.classes.push_back(argv[++i]);
    }
    return fgbench::runAuthorBenchmark(o);
  }
  if (what == "detect") {
    fgbench::Options o;
    o.repeat = 3;
    for (int i = 2; i < argc; ++i) {
      if (!std::strcmp(argv[i], "--scenes") && i + 1 < argc)
        o.scenes = std::atoi(argv[++i]);
      else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc)
        o.repeat = std::atoi(argv[++i]);
    }
    return fgbench::runDetectBenchmark(o);
  }
  if (what != "sim" && what != "all") {
    std::fprintf(stderr, "furnigraph-bench: unknown benchmark '%s' (extract, author, detect, sim)\n", what.c_str());
    return 2;
  }
  int bargc = 1;
  std::vector<char*> bargv{argv[0]};
  for (int i = what == "sim" ? 2 : 1; i < argc; ++i) bargv.push_back(argv[i]), ++bargc;
  benchmark::Initialize(&bargc, bargv.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
