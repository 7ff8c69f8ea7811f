// Depth image + intrinsics -> organized cloud in the camera's optical frame (x right, y down,
// z forward), TUM RGB-D convention: 16-bit PNG, depth = value / depth_scale metres, 0 = no return.
#include <cmath>
#include <csetjmp>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include <png.h>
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

struct PngHeader {
  std::uint32_t width = 0, height = 0;
  int bit_depth = 0, color_type = 0;
  int channels() const { return color_type == 2 ? 3 : color_type == 4 ? 2 : color_type == 6 ? 4 : 1; }
};

/// The PNG's chunk structure (signature, lengths, CRCs, IHDR first, IEND last) and its header, before
/// anything is decoded: the image's size is known, and refused when too large, before a byte is
/// allocated for its pixels (a 2 MB PNG can unpack to gigabytes).
PngHeader checkPng(const std::string& bytes, const std::string& path) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t n = bytes.size();
  if (n < 8 || bytes.compare(0, 8, kPngSignature, 8) != 0)
    throw InputError(path, "cannot decode the image (not a PNG)");
  std::size_t pos = 8;
  bool first = true;
  PngHeader h;
  while (true) {
    if (pos + 12 > n) throw InputError(path, "cannot decode the image (truncated PNG: no IEND chunk)");
    const std::uint32_t len = be32(b + pos);
    if (len > n - pos - 12)
      throw InputError(path, "cannot decode the image (truncated PNG: a chunk runs past the end)");
    const std::string type(bytes, pos + 4, 4);
    if (first && (type != "IHDR" || len != 13))
      throw InputError(path, "cannot decode the image (corrupt PNG: no IHDR first)");
#ifdef FURNIGRAPH_FUZZING
    constexpr bool kCheckCrc = false;  // a fuzzer cannot guess CRCs: it skips them to reach the decoder
#else
    constexpr bool kCheckCrc = true;
#endif
    if (kCheckCrc && (crc32(b + pos + 4, std::size_t(len) + 4) ^ 0xFFFFFFFFu) != be32(b + pos + 8 + len))
      throw InputError(path, "cannot decode the image (corrupt PNG: the " + type + " chunk fails its CRC)");
    if (first) {
      h.width = be32(b + pos + 8);
      h.height = be32(b + pos + 12);
      h.bit_depth = b[pos + 16];
      h.color_type = b[pos + 17];
    }
    first = false;
    pos += 12 + std::size_t(len);
    if (type == "IEND") return h;
  }
}

/// Refuses an image of no pixels or of more pixels than the point limit, from its header.
void checkImageSize(std::uint64_t width, std::uint64_t height, const LoadOptions& options, const std::string& path) {
  if (width == 0 || height == 0) throw InputError(path, "cannot decode the image (it has no pixels)");
  if (height > options.max_points / width)
    throw InputError(path, "the image is " + std::to_string(width) + "x" + std::to_string(height) +
                               " pixels, more than the limit of " + std::to_string(options.max_points) +
                               " points (--max-points; docs/RELIABILITY.md)");
}

struct PngInput {
  const unsigned char* data = nullptr;
  std::size_t size = 0, pos = 0;
  char error[160] = {};
};

void pngRead(png_structp png, png_bytep out, png_size_t n) {
  auto* in = static_cast<PngInput*>(png_get_io_ptr(png));
  if (n > in->size - in->pos) png_error(png, "truncated PNG data");
  std::memcpy(out, in->data + in->pos, n);
  in->pos += n;
}

void pngError(png_structp png, png_const_charp message) {
  auto* in = static_cast<PngInput*>(png_get_error_ptr(png));
  std::snprintf(in->error, sizeof in->error, "%s", message);
  png_longjmp(png, 1);
}

void pngWarning(png_structp, png_const_charp) {}  // libpng would print it on stderr: the one-line rule

/// Decodes into `out` (rows of `row_bytes`, allocated by the caller from the checked header): 16-bit
/// grey in host order, or 8-bit RGB (`rgb`: palettes, grey and 16 bits converted, alpha dropped).
/// libpng through its error callback only: nothing reaches stderr. False with `in.error` set.
/// No C++ object lives in this frame (libpng's errors longjmp back to it).
bool decodePng(PngInput& in, bool rgb, unsigned char* out, std::size_t row_bytes, std::uint32_t rows) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &in, pngError, pngWarning);
  if (!png) return false;
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_set_read_fn(png, &in, pngRead);
#ifdef FURNIGRAPH_FUZZING
  png_set_crc_action(png, PNG_CRC_QUIET_USE, PNG_CRC_QUIET_USE);
#endif
  png_read_info(png, info);
  if (rgb) {
    png_set_expand(png);
    png_set_strip_16(png);
    png_set_strip_alpha(png);
    png_set_gray_to_rgb(png);
  } else {
    // PNG samples are big-endian; the caller reads them as host uint16 (little-endian here).
    static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "depth PNG samples are swapped for a little-endian host");
    png_set_swap(png);
  }
  const int passes = png_set_interlace_handling(png);
  png_read_update_info(png, info);
  if (png_get_rowbytes(png, info) != row_bytes) png_error(png, "unexpected row size");
  for (int pass = 0; pass < passes; ++pass)
    for (std::uint32_t y = 0; y < rows; ++y) png_read_row(png, out + std::size_t(y) * row_bytes, nullptr);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

/// The pixels of a checked PNG (see decodePng), or InputError naming the file and libpng's reason.
std::vector<unsigned char> decodePngOrThrow(const std::string& bytes, const PngHeader& h, bool rgb,
                                            const std::string& path) {
  const std::size_t row_bytes = std::size_t(h.width) * (rgb ? 3u : 2u);
  std::vector<unsigned char> pixels(row_bytes * h.height);
  PngInput in;
  in.data = reinterpret_cast<const unsigned char*>(bytes.data());
  in.size = bytes.size();
  if (!decodePng(in, rgb, pixels.data(), row_bytes, h.height))
    throw InputError(
        path, std::string("cannot decode the image (corrupt PNG: ") + (in.error[0] ? in.error : "libpng failed") + ")");
  return pixels;
}

/// Width and height from a JPEG's start-of-frame marker, 0x0 when there is none before the data.
std::pair<std::uint32_t, std::uint32_t> jpegSize(const std::string& bytes) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  std::size_t pos = 2;
  while (pos + 4 <= bytes.size() && b[pos] == 0xFF) {
    const unsigned marker = b[pos + 1];
    const std::size_t len = (std::size_t(b[pos + 2]) << 8) | b[pos + 3];
    const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof && pos + 9 <= bytes.size())
      return {(std::uint32_t(b[pos + 7]) << 8) | b[pos + 8], (std::uint32_t(b[pos + 5]) << 8) | b[pos + 6]};
    if (marker == 0xDA || len < 2) break;
    pos += 2 + len;
  }
  return {0, 0};
}

/// The colour image beside a depth image of `width` x `height`, as 0xAARRGGBB per pixel: a
/// PNG (libpng) or a JPEG (OpenCV), its size checked from its header before it is decoded.
std::vector<std::uint32_t> loadColor(const std::string& color_path, std::uint32_t width, std::uint32_t height,
                                     const LoadOptions& options) {
  const std::string bytes = detail::readWholeFile(color_path, options);
  auto sizeMismatch = [&](std::uint64_t w, std::uint64_t h) {
    return InputError(color_path, "the colour image is " + std::to_string(w) + "x" + std::to_string(h) +
                                      ", the depth image " + std::to_string(width) + "x" + std::to_string(height));
  };
  std::vector<std::uint32_t> rgb(std::size_t(width) * height);
  if (bytes.compare(0, 8, kPngSignature, 8) == 0) {
    const PngHeader h = checkPng(bytes, color_path);
    if (h.width != width || h.height != height) throw sizeMismatch(h.width, h.height);
    const std::vector<unsigned char> px = decodePngOrThrow(bytes, h, true, color_path);
    for (std::size_t i = 0; i < rgb.size(); ++i)
      rgb[i] = 0xFF000000u | (std::uint32_t(px[3 * i]) << 16) | (std::uint32_t(px[3 * i + 1]) << 8) | px[3 * i + 2];
    return rgb;
  }
  if (bytes.size() < 4 || static_cast<unsigned char>(bytes[0]) != 0xFF || static_cast<unsigned char>(bytes[1]) != 0xD8)
    throw InputError(color_path, "cannot decode the colour image (expected a PNG or a JPEG)");
  const auto [w, h] = jpegSize(bytes);
  if (w == 0 || h == 0) throw InputError(color_path, "cannot decode the colour image (corrupt JPEG: no frame header)");
  if (w != width || h != height) throw sizeMismatch(w, h);
  const cv::Mat color =
      cv::imdecode(cv::Mat(1, int(bytes.size()), CV_8U, const_cast<char*>(bytes.data())), cv::IMREAD_COLOR);
  if (color.empty() || color.cols != int(width) || color.rows != int(height))
    throw InputError(color_path, "cannot decode the colour image (corrupt JPEG)");
  for (std::uint32_t v = 0; v < height; ++v)
    for (std::uint32_t u = 0; u < width; ++u) {
      const auto& bgr = color.at<cv::Vec3b>(int(v), int(u));
      rgb[std::size_t(v) * width + u] =
          0xFF000000u | (std::uint32_t(bgr[2]) << 16) | (std::uint32_t(bgr[1]) << 8) | bgr[0];
    }
  return rgb;
}

}  // namespace

Cloud loadDepthImage(const std::string& depth_path, const DepthIntrinsics& k, const std::string& color_path,
                     const LoadOptions& options) {
  // Existence, directory, empty: the same messages as clouds.
  return parseDepthImage(detail::readWholeFile(depth_path, options), depth_path, k, color_path, options);
}

Cloud parseDepthImage(const std::string& bytes, const std::string& depth_path, const DepthIntrinsics& k,
                      const std::string& color_path, const LoadOptions& options) {
  if (!(k.fx > 0 && k.fy > 0 && std::isfinite(k.cx) && std::isfinite(k.cy) && k.depth_scale > 0))
    throw InputError(depth_path, "invalid intrinsics (fx, fy and depth scale must be > 0)");
  const PngHeader h = checkPng(bytes, depth_path);
  checkImageSize(h.width, h.height, options, depth_path);
  if (h.channels() != 1 || h.bit_depth != 16 || h.color_type == 3)
    throw InputError(depth_path, "a depth image must be a 16-bit single-channel PNG (this one has " +
                                     std::to_string(h.channels()) + " channel(s) of " + std::to_string(h.bit_depth) +
                                     " bits)");
  std::vector<std::uint32_t> color;
  if (!color_path.empty()) color = loadColor(color_path, h.width, h.height, options);
  const std::vector<unsigned char> px = decodePngOrThrow(bytes, h, false, depth_path);
  const std::size_t n = std::size_t(h.width) * h.height;
  Cloud cloud;
  cloud.width = h.width;
  cloud.height = h.height;
  cloud.fields = {"x", "y", "z"};
  cloud.points.resize(n);
  if (!color.empty()) {
    cloud.rgb = std::move(color);
    cloud.fields.push_back("rgb");
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double inv_scale = 1.0 / k.depth_scale;
  for (std::uint32_t v = 0; v < h.height; ++v)
    for (std::uint32_t u = 0; u < h.width; ++u) {
      const std::size_t i = std::size_t(v) * h.width + u;
      std::uint16_t raw = 0;
      std::memcpy(&raw, px.data() + 2 * i, 2);
      const double z = raw * inv_scale;
      if (raw == 0 || z > k.max_depth) {
        cloud.points[i] = Eigen::Vector3f(nan, nan, nan);
      } else {
        cloud.points[i] = Eigen::Vector3f(float((u - k.cx) * z / k.fx), float((v - k.cy) * z / k.fy), float(z));
      }
    }
  detail::validateLoaded(depth_path, cloud, options);
  return cloud;
}

}  // namespace fg
