// Depth image + intrinsics -> organized cloud in the camera's optical frame (x right, y down,
// z forward), TUM RGB-D convention: 16-bit PNG, depth = value / depth_scale metres, 0 = no return.
#include <cmath>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "furnigraph/error.h"
#include "furnigraph/io.h"
#include "io_detail.h"

namespace fg {

Cloud loadDepthImage(const std::string& depth_path, const DepthIntrinsics& k, const std::string& color_path,
                     const LoadOptions& options) {
  (void)detail::readWholeFile(depth_path, options);  // existence, directory, empty: same messages as clouds
  if (!(k.fx > 0 && k.fy > 0 && std::isfinite(k.cx) && std::isfinite(k.cy) && k.depth_scale > 0))
    throw InputError(depth_path, "invalid intrinsics (fx, fy and depth scale must be > 0)");
  const cv::Mat depth = cv::imread(depth_path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  if (depth.empty()) throw InputError(depth_path, "cannot decode the image (not a PNG, or corrupt)");
  if (depth.channels() != 1 || depth.depth() != CV_16U)
    throw InputError(depth_path, "a depth image must be a 16-bit single-channel PNG (this one has " +
                                     std::to_string(depth.channels()) + " channel(s) of " +
                                     std::to_string(8 * depth.elemSize1()) + " bits)");
  const std::size_t n = std::size_t(depth.rows) * std::size_t(depth.cols);
  if (n > options.max_points) throw InputError(depth_path, "the image has more pixels than the point limit");
  cv::Mat color;
  if (!color_path.empty()) {
    (void)detail::readWholeFile(color_path, options);
    color = cv::imread(color_path, cv::IMREAD_COLOR);
    if (color.empty()) throw InputError(color_path, "cannot decode the colour image");
    if (color.rows != depth.rows || color.cols != depth.cols)
      throw InputError(color_path, "the colour image is " + std::to_string(color.cols) + "x" +
                                       std::to_string(color.rows) + ", the depth image " + std::to_string(depth.cols) +
                                       "x" + std::to_string(depth.rows));
  }
  Cloud cloud;
  cloud.width = std::uint32_t(depth.cols);
  cloud.height = std::uint32_t(depth.rows);
  cloud.fields = {"x", "y", "z"};
  cloud.points.resize(n);
  if (!color.empty()) {
    cloud.rgb.resize(n);
    cloud.fields.push_back("rgb");
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double inv_scale = 1.0 / k.depth_scale;
  for (int v = 0; v < depth.rows; ++v) {
    const auto* row = depth.ptr<std::uint16_t>(v);
    for (int u = 0; u < depth.cols; ++u) {
      const std::size_t i = std::size_t(v) * std::size_t(depth.cols) + std::size_t(u);
      const double z = row[u] * inv_scale;
      if (row[u] == 0 || z > k.max_depth) {
        cloud.points[i] = Eigen::Vector3f(nan, nan, nan);
      } else {
        cloud.points[i] = Eigen::Vector3f(float((u - k.cx) * z / k.fx), float((v - k.cy) * z / k.fy), float(z));
      }
      if (!color.empty()) {
        const auto& bgr = color.at<cv::Vec3b>(v, u);
        cloud.rgb[i] = 0xFF000000u | (std::uint32_t(bgr[2]) << 16) | (std::uint32_t(bgr[1]) << 8) | bgr[0];
      }
    }
  }
  detail::validateLoaded(depth_path, cloud, options);
  return cloud;
}

}  // namespace fg
