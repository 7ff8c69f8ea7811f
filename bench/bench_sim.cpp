// Render time of the virtual Kinect (issue: simulator): one 640x480 frame of a room with six
// pieces of furniture, single-threaded (Embree device "threads=1"). Goal: well under 50 ms.
#include <benchmark/benchmark.h>

#include "furnigraph/sim/generate.h"

namespace {

using namespace fg::sim;

struct SixPieces {
  Room room;
  Eigen::Isometry3f pose;
  SixPieces() {
    room = makeRoom(Eigen::Vector2f(-3.5f, -3.5f), Eigen::Vector2f(3.5f, 3.5f));
    const Eigen::Vector3f at[6] = {{-1.6f, 1.2f, 0},  {0.0f, 1.6f, 0}, {1.6f, 1.2f, 0},
                                   {-1.2f, -0.2f, 0}, {0.2f, 0.0f, 0}, {1.6f, -0.4f, 0}};
    for (int k = 0; k < 6; ++k) {
      PlacedObject o;
      o.id = kFirstFurnitureId + std::uint32_t(k);
      o.kind = "furniture";
      o.model = makeFurniture(FurnitureClass(k));
      o.pose.translation() = at[k];
      o.pose.linear() = Eigen::AngleAxisf(0.4f * float(k), Eigen::Vector3f::UnitZ()).toRotationMatrix();
      room.objects.push_back(o);
    }
    pose = lookAt(Eigen::Vector3f(0, -3.0f, 1.3f), Eigen::Vector3f(0, 0.5f, 0.4f));
  }
};

void renderFrame(benchmark::State& state, bool noise) {
  static const SixPieces scene;
  const Renderer renderer(scene.room.worldObjects());
  SensorParams p;
  p.noise = noise;
  std::uint64_t seed = 1;
  std::size_t returns = 0;
  for (auto _ : state) {
    RenderResult r = renderer.render(scene.pose, scene.pose, p, seed++);
    returns = 0;
    for (const auto& [id, n] : r.pixels) returns += n;
    benchmark::DoNotOptimize(r.cloud.points.data());
  }
  state.counters["returns"] = double(returns);
  state.counters["rays/s"] =
      benchmark::Counter(double(p.width * p.height) * double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_SimRenderKinectFrameSixPieces(benchmark::State& s) {
  renderFrame(s, true);
}
void BM_SimRenderNoiseFreeFrameSixPieces(benchmark::State& s) {
  renderFrame(s, false);
}
BENCHMARK(BM_SimRenderKinectFrameSixPieces)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_SimRenderNoiseFreeFrameSixPieces)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

}  // namespace
