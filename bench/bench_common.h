#pragma once

#include <algorithm>
#include <string>
#include <vector>

namespace fgbench {

struct Options {
  std::string source_dir = FG_SOURCE_DIR;
  int scenes = 20;
  int repeat = 5;
  bool ours_only = false;
  int sets = 1;                      ///< author: sets of simulated views per class (seeds 40 + 100 s + class)
  bool misses = false;               ///< author: list every view that misses the accuracy goal
  std::vector<std::string> classes;  ///< author: only these classes (empty: all six)
  std::vector<std::string> params;   ///< author: NAME=VALUE overrides of our registration, segmentation, authoring
};

inline double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t k = std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5));
  return v[k];
}
inline double median(const std::vector<double>& v) {
  return percentile(v, 0.5);
}

int runExtractBenchmark(const Options& opt);
int runAuthorBenchmark(const Options& opt);
int runDetectBenchmark(const Options& opt);

}  // namespace fgbench
