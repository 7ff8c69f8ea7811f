// furnigraph-bench detect: the whole detection per 640x480 frame (extraction + scene graphs +
// matching) and how it grows with the library: 6 models (the typical pieces), the shipped library
// (43 models), 50 and 200 (the shipped models, cycled, their features scaled by up to +-15 % so
// that no two are alike). PCL has no furniture detector; its plane segmentation, the stage it
// does have, is compared in `furnigraph-bench extract`. Each library is timed as the detector
// ships (the vetoes of the rules) and with the verification against the sensor (`--verify true`,
// docs/DETECTION.md "Verification"). The real frames of tests/data/real are timed apart, never
// in the simulated median.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>

#include "bench_common.h"
#include "furnigraph/cloud.h"
#include "furnigraph/detect.h"
#include "furnigraph/io.h"
#include "furnigraph/level.h"
#include "furnigraph/sim/generate.h"

namespace fgbench {
namespace {

fg::ModelLibrary scaled(const fg::ModelLibrary& base, std::size_t n, std::uint32_t seed) {
  fg::ModelLibrary lib;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.85f, 1.15f);
  for (std::size_t k = 0; k < n; ++k) {
    fg::FurnitureModelFile m = base.models[k % base.models.size()];
    if (k >= base.models.size()) {
      m.name += "_" + std::to_string(k);
      for (fg::Node& node : m.graph.nodes) {
        node.features.height *= u(rng);
        node.features.area *= u(rng);
      }
    }
    lib.models.push_back(std::move(m));
    lib.files.push_back(base.files[k % base.files.size()]);
    lib.shapes.push_back(base.shapes[k % base.shapes.size()]);
  }
  return lib;
}

/// The models of `base` named `names`, in that order.
fg::ModelLibrary pick(const fg::ModelLibrary& base, const std::vector<std::string>& names) {
  fg::ModelLibrary lib;
  for (const std::string& n : names)
    for (std::size_t k = 0; k < base.models.size(); ++k)
      if (base.models[k].name == n) {
        lib.models.push_back(base.models[k]);
        lib.files.push_back(base.files[k]);
        lib.shapes.push_back(base.shapes[k]);
      }
  return lib;
}

/// One library's figures on a set of frames.
struct Figures {
  std::vector<double> total, ex, gr, ma, ve;
  std::size_t found = 0;
};

Figures timeFrames(const std::vector<fg::Cloud>& frames, const fg::ModelLibrary& lib, const fg::DetectionParams& params,
                   int repeat) {
  Figures f;
  for (int r = 0; r < repeat; ++r)
    for (const fg::Cloud& c : frames) {
      const auto t0 = std::chrono::steady_clock::now();
      const fg::DetectionResult d = fg::detectFurniture(c, lib, params);
      f.total.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      f.ex.push_back(d.timings.extract_ms), f.gr.push_back(d.timings.graphs_ms), f.ma.push_back(d.timings.match_ms);
      f.ve.push_back(d.timings.verify_ms);
      f.found += d.detections.size();
    }
  return f;
}

/// The real organized frames of tests/data/real, levelled.
std::vector<fg::Cloud> realFrames(const std::string& source_dir) {
  std::vector<fg::Cloud> frames;
  for (const char* name :
       {"office1.pcd", "region_growing_rgb_tutorial.pcd", "capture0001.pcd", "five_people.pcd", "tum/TUM_depth.png"}) {
    fg::Cloud c = fg::loadCloud(source_dir + "/tests/data/real/" + name);
    fg::levelCloud(c);
    frames.push_back(std::move(c));
  }
  return frames;
}

}  // namespace

int runDetectBenchmark(const Options& opt) {
  const std::string dir = opt.source_dir + "/models";
  const fg::ModelLibrary shipped = fg::loadModelLibrary(dir, true);
  const fg::ModelLibrary typical =
      pick(shipped, {"dining_table", "chair", "couch", "center_table", "bed", "chest_of_drawers"});
  std::vector<fg::Cloud> frames;
  for (int k = 0; k < opt.scenes; ++k) {
    const auto s = fg::sim::simulateScene(fg::sim::ScenesParams{}, fg::sim::SensorParams{}, 1000 + std::uint64_t(k),
                                          opt.source_dir + "/resources/meshes");
    fg::Cloud c = s.view.cloud;
    fg::levelCloud(c);
    frames.push_back(std::move(c));
  }
  const std::vector<fg::Cloud> real = realFrames(opt.source_dir);
  std::printf(
      "furnigraph-bench detect: %d simulated 640x480 scenes and %zu real frames (reported apart), %d repeat(s), "
      "single thread\n\n",
      opt.scenes, real.size(), opt.repeat);
  std::printf(
      "| library | decision | simulated: per frame (median) | p95 | extraction | graphs | matching | of it "
      "verification | "
      "detections per frame | real: median | real: worst |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  const std::string shipped_name = std::to_string(shipped.models.size()) + " models (shipped)";
  const std::pair<std::string, fg::ModelLibrary> libs[] = {{"6 models (typical pieces)", typical},
                                                           {shipped_name, shipped},
                                                           {"50 models", scaled(shipped, 50, 1)},
                                                           {"200 models", scaled(shipped, 200, 2)}};
  double median6 = 0, median200 = 0, verified6 = 0, verified200 = 0;
  for (const auto& [name, lib] : libs)
    for (bool verify : {false, true}) {
      fg::DetectionParams params;
      params.verify = verify;
      const Figures f = timeFrames(frames, lib, params, opt.repeat);
      const Figures r = timeFrames(real, lib, params, opt.repeat);
      std::printf(
          "| %-26s | %-8s | %7.2f ms | %7.2f ms | %6.2f ms | %5.2f ms | %6.2f ms | %6.2f ms | %4.2f | %6.2f ms | "
          "%6.2f ms |\n",
          name.c_str(), verify ? "verified" : "vetoes", median(f.total), percentile(f.total, 0.95), median(f.ex),
          median(f.gr), median(f.ma), median(f.ve), double(f.found) / double(f.total.size()), median(r.total),
          *std::max_element(r.total.begin(), r.total.end()));
      double& m6 = verify ? verified6 : median6;
      double& m200 = verify ? verified200 : median200;
      if (lib.models.size() == 6) m6 = median(f.total);
      if (lib.models.size() == 200) m200 = median(f.total);
    }
  std::printf("\ngoals: <= 10 ms median with 6 models (%s; verified %s), <= 20 ms with 200 (%s; verified %s)\n",
              median6 <= 10 ? "met" : "missed", verified6 <= 10 ? "met" : "missed", median200 <= 20 ? "met" : "missed",
              verified200 <= 20 ? "met" : "missed");
  return 0;
}

}  // namespace fgbench
