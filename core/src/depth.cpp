// Depth image + intrinsics -> organized cloud in the camera's optical frame (x right, y down,
// z forward), TUM RGB-D convention: 16-bit PNG, depth = value / depth_scale metres, 0 = no return.
#include <cmath>
#include <cstdint>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "furnigraph/error.h"
#include "furnigraph/io.h"
#include "io_detail.h"

namespace fg {
namespace {

constexpr char kPngSignature[] = "\x89PNG\r\n\x1a\n";

std::uint32_t crc32(const unsigned char* p, std::size_t n, std::uint32_t crc = 0xFFFFFFFFu) {
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return crc;
}

std::uint32_t be32(const unsigned char* p) {
  return (std::uint32_t(p[0]) << 24) | (std::uint32_t(p[1]) << 16) | (std::uint32_t(p[2]) << 8) | p[3];
}

/// The PNG's chunk structure (signature, lengths, CRCs, IHDR first, IEND last) before OpenCV decodes it:
/// libpng reports a truncated or corrupt file on stderr by itself, which would break the one-line rule,
/// and a file cut short can decode to an image half made up.
void checkPng(const std::string& bytes, const std::string& path) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t n = bytes.size();
  if (n < 8 || bytes.compare(0, 8, kPngSignature, 8) != 0) throw InputError(path, "cannot decode the image (not a PNG)");
  std::size_t pos = 8;
  bool first = true;
  while (true) {
    if (pos + 12 > n) throw InputError(path, "cannot decode the image (truncated PNG: no IEND chunk)");
    const std::uint32_t len = be32(b + pos);
    if (len > n - pos - 12) throw InputError(path, "cannot decode the image (truncated PNG: a chunk runs past the end)");
    const std::string type(bytes, pos + 4, 4);
    if (first && type != "IHDR") throw InputError(path, "cannot decode the image (corrupt PNG: no IHDR first)");
    first = false;
    const std::uint32_t crc = crc32(b + pos + 4, std::size_t(len) + 4) ^ 0xFFFFFFFFu;
    if (crc != be32(b + pos + 8 + len))
      throw InputError(path, "cannot decode the image (corrupt PNG: the " + type + " chunk fails its CRC)");
    pos += 12 + std::size_t(len);
    if (type == "IEND") return;
  }
}

}  // namespace

Cloud loadDepthImage(const std::string& depth_path, const DepthIntrinsics& k, const std::string& color_path,
                     const LoadOptions& options) {
  // Existence, directory, empty: the same messages as clouds.
  const std::string bytes = detail::readWholeFile(depth_path, options);
  if (!(k.fx > 0 && k.fy > 0 && std::isfinite(k.cx) && std::isfinite(k.cy) && k.depth_scale > 0))
    throw InputError(depth_path, "invalid intrinsics (fx, fy and depth scale must be > 0)");
  checkPng(bytes, depth_path);
  const cv::Mat depth = cv::imdecode(cv::Mat(1, int(bytes.size()), CV_8U, const_cast<char*>(bytes.data())),
                                     cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  if (depth.empty()) throw InputError(depth_path, "cannot decode the image (not a PNG, or corrupt)");
  if (depth.channels() != 1 || depth.depth() != CV_16U)
    throw InputError(depth_path, "a depth image must be a 16-bit single-channel PNG (this one has " +
                                     std::to_string(depth.channels()) + " channel(s) of " +
                                     std::to_string(8 * depth.elemSize1()) + " bits)");
  const std::size_t n = std::size_t(depth.rows) * std::size_t(depth.cols);
  if (n > options.max_points) throw InputError(depth_path, "the image has more pixels than the point limit");
  cv::Mat color;
  if (!color_path.empty()) {
    const std::string cbytes = detail::readWholeFile(color_path, options);
    if (cbytes.compare(0, 8, kPngSignature, 8) == 0) checkPng(cbytes, color_path);
    color = cv::imdecode(cv::Mat(1, int(cbytes.size()), CV_8U, const_cast<char*>(cbytes.data())), cv::IMREAD_COLOR);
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
