// furnigraph-bench extract: our height-histogram extraction vs PCL's plane segmentation, side by
// side on the same frames, single-threaded, with quality against the simulator's ground truth.
//   - PCL SACSegmentation used as the thesis did (Table 4.1): planes extracted one after another
//     from the full cloud until few points remain;
//   - PCL OrganizedMultiPlaneSegmentation with integral-image normals (the organized-cloud method).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <string>
#include <vector>

#include <pcl/console/print.h>
#include <pcl/features/integral_image_normal.h>
#include <pcl/filters/extract_indices.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/organized_multi_plane_segmentation.h>
#include <pcl/segmentation/sac_segmentation.h>

#include "bench_common.h"
#include "furnigraph/components.h"
#include "furnigraph/io.h"
#include "furnigraph/level.h"
#include "furnigraph/sim/generate.h"

namespace fgbench {
namespace {

using Clock = std::chrono::steady_clock;

struct Frame {
  std::string name;
  fg::Cloud cloud;  // levelled
  bool has_truth = false;
  std::vector<std::pair<std::uint32_t, std::vector<int>>> main_surfaces;  // object id -> its main-surface points
};

/// The points of each piece of furniture's main surface (label + height band): the recall's truth.
void addTruth(Frame& f, const fg::sim::Room& room) {
  for (const auto& o : room.objects) {
    if (o.kind != "furniture" || o.model.main_height <= 0) continue;
    std::vector<int> idx;
    for (std::size_t i = 0; i < f.cloud.size(); ++i) {
      const auto& p = f.cloud.points[i];
      if (p.allFinite() && f.cloud.label[i] == o.id && p.z() > o.model.main_height - 0.05f &&
          p.z() < o.model.main_height + 0.03f)
        idx.push_back(int(i));
    }
    if (idx.size() > 200) f.main_surfaces.emplace_back(o.id, std::move(idx));
  }
  f.has_truth = true;
}

struct Quality {
  std::size_t planes = 0;
  double purity_num = 0, purity_den = 0;  // points of a plane with its majority label
  double recall_sum = 0;
  std::size_t recall_n = 0;
};

void scorePlanes(const Frame& f, const std::vector<std::vector<int>>& planes, Quality& q) {
  q.planes += planes.size();
  if (!f.has_truth) return;
  for (const auto& pl : planes) {
    std::map<std::uint32_t, std::size_t> count;
    for (int i : pl) ++count[f.cloud.label[std::size_t(i)]];
    std::size_t best = 0;
    for (const auto& [id, n] : count) best = std::max(best, n);
    q.purity_num += double(best);
    q.purity_den += double(pl.size());
  }
  for (const auto& [id, truth] : f.main_surfaces) {
    std::vector<char> in(f.cloud.size(), 0);
    for (int i : truth) in[std::size_t(i)] = 1;
    std::size_t best = 0;
    for (const auto& pl : planes) {
      std::size_t n = 0;
      for (int i : pl) n += in[std::size_t(i)];
      best = std::max(best, n);
    }
    q.recall_sum += double(best) / double(truth.size());
    ++q.recall_n;
  }
}

fg::ExtractionTimings g_stage_sum;  // summed over the frames, for the stage breakdown
int g_stage_n = 0;
fg::ExtractionTimings g_frame_sum;  // summed over the current frame's repetitions
int g_frame_n = 0;

void addTimings(fg::ExtractionTimings& sum, const fg::ExtractionTimings& t) {
  sum.histogram_ms += t.histogram_ms;
  sum.peaks_ms += t.peaks_ms;
  sum.horizontal_ms += t.horizontal_ms;
  sum.residual_ms += t.residual_ms;
  sum.vertical_ms += t.vertical_ms;
  sum.features_ms += t.features_ms;
  sum.total_ms += t.total_ms;
}

std::vector<std::vector<int>> ours(const fg::Cloud& c) {
  const fg::ExtractionResult r = fg::extractComponents(c);
  addTimings(g_stage_sum, r.timings);
  ++g_stage_n;
  addTimings(g_frame_sum, r.timings);
  ++g_frame_n;
  std::vector<std::vector<int>> planes;
  for (const auto& comp : r.components)
    if (comp.type == fg::ComponentType::Horizontal) planes.push_back(comp.indices);
  return planes;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr toPcl(const fg::Cloud& c, bool keep_organized) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
  pc->resize(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) (*pc)[i].getVector3fMap() = c.points[i];
  if (keep_organized && c.organized()) {
    pc->width = c.width;
    pc->height = c.height;
    pc->is_dense = false;
  } else {
    pc->width = std::uint32_t(c.size());
    pc->height = 1;
  }
  return pc;
}

/// Thesis-style RANSAC: on the finite points above the floor, extract planes one after another until
/// fewer than 10 % of the points remain or a plane has fewer than 1,000 inliers (at most 20).
std::vector<std::vector<int>> ransacPlanes(const fg::Cloud& c) {
  std::vector<int> idx;
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c.points[i].allFinite() && c.points[i].z() >= 0.03f) idx.push_back(int(i));
  pcl::PointCloud<pcl::PointXYZ>::Ptr all = toPcl(c, false);
  pcl::SACSegmentation<pcl::PointXYZ> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_PLANE);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(0.02);
  seg.setMaxIterations(1000);
  seg.setInputCloud(all);
  std::vector<std::vector<int>> planes;
  const std::size_t stop = idx.size() / 10;
  while (idx.size() > stop && planes.size() < 20) {
    pcl::IndicesPtr rest(new pcl::Indices(idx.begin(), idx.end()));
    seg.setIndices(rest);
    pcl::PointIndices inl;
    pcl::ModelCoefficients coeff;
    seg.segment(inl, coeff);
    if (inl.indices.size() < 1000) break;
    std::vector<char> used(c.size(), 0);
    for (int i : inl.indices) used[std::size_t(i)] = 1;
    planes.emplace_back(inl.indices.begin(), inl.indices.end());
    std::vector<int> next;
    for (int i : idx)
      if (!used[std::size_t(i)]) next.push_back(i);
    idx.swap(next);
  }
  return planes;
}

std::vector<std::vector<int>> organizedPlanes(const fg::Cloud& c) {
  std::vector<std::vector<int>> planes;
  if (!c.organized()) return planes;
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc = toPcl(c, true);
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setNormalEstimationMethod(ne.COVARIANCE_MATRIX);
  ne.setMaxDepthChangeFactor(0.02f);
  ne.setNormalSmoothingSize(10.0f);
  ne.setInputCloud(pc);
  ne.compute(*normals);
  pcl::OrganizedMultiPlaneSegmentation<pcl::PointXYZ, pcl::Normal, pcl::Label> mps;
  mps.setMinInliers(1000);
  mps.setAngularThreshold(3.0 * M_PI / 180.0);
  mps.setDistanceThreshold(0.02);
  mps.setInputNormals(normals);
  mps.setInputCloud(pc);
  std::vector<pcl::PlanarRegion<pcl::PointXYZ>, Eigen::aligned_allocator<pcl::PlanarRegion<pcl::PointXYZ>>> regions;
  std::vector<pcl::ModelCoefficients> coeffs;
  std::vector<pcl::PointIndices> inliers, boundary_idx, label_idx;
  pcl::PointCloud<pcl::Label>::Ptr labels(new pcl::PointCloud<pcl::Label>);
  std::vector<pcl::PointIndices> label_indices;
  mps.segmentAndRefine(regions, coeffs, inliers, labels, label_indices, boundary_idx);
  for (const auto& in : inliers) planes.emplace_back(in.indices.begin(), in.indices.end());
  return planes;
}

struct Method {
  const char* name;
  std::vector<std::vector<int>> (*run)(const fg::Cloud&);
  std::vector<double> ms;
  Quality q;
};

}  // namespace

int runExtractBenchmark(const Options& opt) {
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  std::vector<Frame> frames;
  // 20 simulated 640x480 scenes (fixed seeds) and the real organized clouds, levelled.
  for (int k = 0; k < opt.scenes; ++k) {
    const auto s = fg::sim::simulateScene(fg::sim::ScenesParams{}, fg::sim::SensorParams{}, 1000 + std::uint64_t(k),
                                          opt.source_dir + "/resources/meshes");
    Frame f;
    f.name = "sim_scene_" + std::to_string(k);
    f.cloud = s.view.cloud;
    fg::levelCloud(f.cloud);
    addTruth(f, s.room);
    frames.push_back(std::move(f));
  }
  for (const char* name :
       {"office1.pcd", "region_growing_rgb_tutorial.pcd", "capture0001.pcd", "five_people.pcd", "tum/TUM_depth.png"}) {
    Frame f;
    f.name = name;
    f.cloud = fg::loadCloud(opt.source_dir + "/tests/data/real/" + name);
    fg::levelCloud(f.cloud);
    frames.push_back(std::move(f));
  }
  // Per frame, ours' stage times summed over its repetitions, and their number.
  struct FrameStages {
    fg::ExtractionTimings sum;
    int runs = 0;
  };
  std::vector<FrameStages> frame_stages;
  std::vector<Method> methods = {{"ours (height histogram)", ours, {}, {}},
                                 {"PCL SACSegmentation, sequential (thesis Table 4.1)", ransacPlanes, {}, {}},
                                 {"PCL OrganizedMultiPlaneSegmentation + integral normals", organizedPlanes, {}, {}}};
  std::printf(
      "extraction benchmark: %zu frames (%d simulated scenes with ground truth, %zu real), %d repetitions of ours\n",
      frames.size(), opt.scenes, frames.size() - std::size_t(opt.scenes), opt.repeat);
  for (Method& m : methods) {
    if (opt.ours_only && &m != &methods[0]) continue;
    for (const Frame& f : frames) {
      const int reps = &m == &methods[0] ? opt.repeat : 1;
      std::vector<std::vector<int>> planes;
      std::vector<double> runs;
      g_frame_sum = {};
      g_frame_n = 0;
      for (int r = 0; r < reps; ++r) {
        const auto t0 = Clock::now();
        planes = m.run(f.cloud);
        runs.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      }
      m.ms.push_back(median(runs));  // the frame's median over its repetitions
      if (&m == &methods[0]) frame_stages.push_back({g_frame_sum, std::max(1, g_frame_n)});
      scorePlanes(f, planes, m.q);
    }
  }
  std::printf("\n%-56s %10s %10s %8s %8s %9s %9s\n", "method", "median ms", "p95 ms", "x ours", "planes", "purity",
              "recall");
  const double ours_median = median(methods[0].ms);
  for (const Method& m : methods) {
    if (m.ms.empty()) continue;
    const double med = median(m.ms);
    std::printf("%-56s %10.2f %10.2f %8.1f %8zu %8.1f%% %8.1f%%\n", m.name, med, percentile(m.ms, 0.95),
                med / ours_median, m.q.planes, 100.0 * m.q.purity_num / std::max(1.0, m.q.purity_den),
                100.0 * m.q.recall_sum / double(std::max<std::size_t>(1, m.q.recall_n)));
  }
  std::printf(
      "\n(ms: per 640x480 frame, single-threaded; for ours each frame's median of %d runs; purity: share of a\n"
      " plane's points from its majority object; recall: share of each furniture main surface's points in\n"
      " its best plane; both on the simulated scenes. PCL's planes are all planes, ours the H components.)\n",
      opt.repeat);
  const double n = double(std::max(1, g_stage_n));
  std::printf(
      "\nours, mean per stage (ms): histogram %.2f, peaks %.2f, horizontal %.2f (round 2 %.2f), vertical %.2f, "
      "features %.2f, total "
      "%.2f\n",
      g_stage_sum.histogram_ms / n, g_stage_sum.peaks_ms / n, g_stage_sum.horizontal_ms / n,
      g_stage_sum.residual_ms / n, g_stage_sum.vertical_ms / n, g_stage_sum.features_ms / n, g_stage_sum.total_ms / n);
  // The stages of the frames around the median: the median is what the goal is about, and the
  // large real frames dominate the means above.
  std::vector<std::size_t> order(methods[0].ms.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return methods[0].ms[a] < methods[0].ms[b]; });
  if (order.size() >= 5) {
    fg::ExtractionTimings mid;
    double reps = 0;
    for (std::size_t k = order.size() / 2 - 2; k <= order.size() / 2 + 2; ++k) {
      addTimings(mid, frame_stages[order[k]].sum);
      reps += double(frame_stages[order[k]].runs);
    }
    std::printf(
        "ours, mean per stage of the 5 frames around the median (ms): histogram %.2f, peaks %.2f, horizontal %.2f "
        "(round 2 %.2f), vertical %.2f, features %.2f\n",
        mid.histogram_ms / reps, mid.peaks_ms / reps, mid.horizontal_ms / reps, mid.residual_ms / reps,
        mid.vertical_ms / reps, mid.features_ms / reps);
  }
  std::printf("\nper frame (ms; for ours also its stages: histogram, peaks, horizontal, vertical, features):\n");
  for (std::size_t i = 0; i < frames.size(); ++i) {
    std::printf("  %-34s", frames[i].name.c_str());
    for (const Method& m : methods)
      if (i < m.ms.size()) std::printf(" %10.2f", m.ms[i]);
    if (i < frame_stages.size()) {
      const fg::ExtractionTimings& st = frame_stages[i].sum;
      const double reps = double(frame_stages[i].runs);
      std::printf("   (%.2f %.2f %.2f %.2f %.2f)", st.histogram_ms / reps, st.peaks_ms / reps, st.horizontal_ms / reps,
                  st.vertical_ms / reps, st.features_ms / reps);
    }
    std::printf("\n");
  }
  return 0;
}

}  // namespace fgbench
