// furnigraph-bench: the project's own code against baselines, side by side on the same frames.
// Google Benchmark; run `furnigraph-bench --benchmark_filter=Sim` for one group.
#include <benchmark/benchmark.h>

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
