// furnigraph-bench author: the whole authoring pipeline on 8 simulated Kinect views (640x480 =
// 307,200 points each) of each furniture class, with our registration (point-to-plane ICP in x, y,
// yaw, normal-compatible matches) and with plain PCL point-to-point ICP, on the same inputs:
// time and accuracy side by side.
#include <chrono>
#include <cstdio>

#include "bench_common.h"
#include "furnigraph/author.h"
#include "furnigraph/error.h"
#include "furnigraph/sim/generate.h"

namespace fgbench {

namespace {

struct Run {
  std::vector<double> total_ms, register_ms, err_mm, err_deg;
  std::size_t accepted = 0, views = 0, failed = 0;
};

void once(const fg::sim::ViewSet& set, const fg::AuthorParams& p, Run& run) {
  std::vector<fg::Cloud> clouds;
  std::vector<std::string> names;
  for (std::size_t k = 0; k < set.views.size(); ++k)
    clouds.push_back(set.views[k].cloud), names.push_back("view_" + std::to_string(k));
  run.views += clouds.size();
  try {
    const fg::AuthorResult r = fg::authorModel(clouds, names, p);
    run.total_ms.push_back(r.total_ms);
    run.register_ms.push_back(r.register_ms);
    std::vector<Eigen::Isometry3f> est, truth;
    for (std::size_t k = 0; k < r.views.size(); ++k)
      if (r.registration.views[k].verdict == fg::ViewVerdict::Accepted)
        est.push_back(r.views[k].final_pose), truth.push_back(set.views[k].true_pose);
    run.accepted += est.size();
    for (const auto& e : fg::sim::poseErrorsAt(est, truth, r.focus, true))
      run.err_mm.push_back(e.translation * 1000), run.err_deg.push_back(e.rotation_deg);
  } catch (const fg::Error& e) {
    ++run.failed;
    std::fprintf(stderr, "  failed: %s\n", e.what());
  }
}

}  // namespace

int runAuthorBenchmark(const Options& opt) {
  fg::sim::ViewsParams vp;
  vp.pose_error_translation = 0.02f;
  vp.pose_error_rotation_deg = 1.5f;
  fg::AuthorParams ours;
  fg::AuthorParams plain = ours;
  plain.registration.method = fg::IcpMethod::PointToPoint;
  plain.registration.full_dof = true;
  Run a, b;
  std::printf("furnigraph-bench author: 8 views x 640x480 per class, pose error 2 cm / 1.5 deg, %d repeat(s)\n",
              opt.repeat);
  for (int c = 0; c < 6; ++c) {
    const auto cls = fg::sim::FurnitureClass(c);
    const fg::sim::ViewSet set = fg::sim::simulateViews(cls, vp, fg::sim::SensorParams{}, 40 + std::uint64_t(c));
    for (int r = 0; r < opt.repeat; ++r) {
      once(set, ours, a);
      once(set, plain, b);
    }
    std::printf("  %-18s ours %6.0f ms  plain %6.0f ms\n", fg::sim::className(cls), a.total_ms.back(),
                b.total_ms.empty() ? 0.0 : b.total_ms.back());
  }
  auto row = [](const char* name, const Run& r, double ref_ms) {
    std::printf("| %-34s | %7.0f ms | %7.0f ms | %5.2fx | %6.1f mm | %6.1f mm | %5.2f deg | %5.2f deg | %zu/%zu |\n", name,
                median(r.total_ms), median(r.register_ms), median(r.total_ms) / ref_ms, median(r.err_mm),
                percentile(r.err_mm, 0.95), median(r.err_deg), percentile(r.err_deg, 0.95), r.accepted, r.views);
  };
  std::printf("\n| registration | end to end (median) | registration | vs ours | error at the object (median) | p95 | "
              "rotation (median) | p95 | views accepted |\n|---|---|---|---|---|---|---|---|---|\n");
  row("ours: point-to-plane, x/y/yaw", a, median(a.total_ms));
  row("PCL point-to-point ICP (6 DOF)", b, median(a.total_ms));
  std::printf("\ngoal: <= 3000 ms end to end for 8 views; ours %s\n", median(a.total_ms) <= 3000 ? "meets it" : "misses it");
  return a.failed ? 1 : 0;
}

}  // namespace fgbench
