// Helpers for the core tests: temporary folders, synthetic clouds with known geometry.
#pragma once

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "furnigraph/cloud.h"

namespace fg::test {

/// A fresh folder under the system temp dir, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() / ("fg_test_" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

inline std::string dataPath(const std::string& rel) {
  return std::string(FG_TEST_DATA_DIR) + "/" + rel;
}

/// A level room patch: a floor (size x size m, one point every `step` m) and a table top of
/// 1.2 x 0.8 m at `table_height` with four legs, in the world frame (z up, floor z = 0).
inline Cloud levelScene(float size = 4.0f, float step = 0.02f, float table_height = 0.75f, float noise = 0.0f,
                        unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, noise > 0 ? noise : 1e-9f);
  Cloud c;
  auto add = [&](float x, float y, float z) { c.points.emplace_back(x + n(rng), y + n(rng), z + n(rng)); };
  for (float x = -size / 2; x < size / 2; x += step)
    for (float y = -size / 2; y < size / 2; y += step) add(x, y, 0.0f);
  for (float x = -0.6f; x < 0.6f; x += step)
    for (float y = -0.4f; y < 0.4f; y += step) add(x, y, table_height);
  for (float sx : {-0.55f, 0.55f})
    for (float sy : {-0.35f, 0.35f})
      for (float z = 0.02f; z < table_height; z += step) add(sx, sy, z);
  c.width = std::uint32_t(c.points.size());
  c.height = 1;
  c.fields = {"x", "y", "z"};
  return c;
}

}  // namespace fg::test
