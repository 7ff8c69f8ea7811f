// PLY reader and writer for point clouds (ascii, binary_little_endian, binary_big_endian).
// Reads the `vertex` element's x, y, z (float or double), red/green/blue[/alpha] and label;
// skips every other element and property, lists included. Organized clouds keep their grid
// through `obj_info num_cols/num_rows` (as PCL writes them), the VIEWPOINT through a
// `comment furnigraph viewpoint tx ty tz qw qx qy qz` line, and Cloud::known_level through a
// `comment furnigraph level` line.
// Own reader for the same reason as pcd.cpp: pcl::PLYReader lives in the VTK-linked pcl_io.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <ostream>
#include <sstream>

#include "furnigraph/error.h"
#include "furnigraph/io.h"
#include "io_detail.h"

namespace fg {
namespace {

enum class PlyFormat { Ascii, BinaryLE, BinaryBE };

struct PlyProperty {
  std::string name;
  int size = 4;     // bytes of the value (or of each list item)
  char kind = 'f';  // 'f' float, 'i' signed, 'u' unsigned
  bool list = false;
  int count_size = 1;  // bytes of the list count
  char count_kind = 'u';
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> props;
};

bool plyType(const std::string& t, int& size, char& kind) {
  static const struct {
    const char* n;
    int s;
    char k;
  } kTypes[] = {{"char", 1, 'i'},  {"int8", 1, 'i'},    {"uchar", 1, 'u'},  {"uint8", 1, 'u'},
                {"short", 2, 'i'}, {"int16", 2, 'i'},   {"ushort", 2, 'u'}, {"uint16", 2, 'u'},
                {"int", 4, 'i'},   {"int32", 4, 'i'},   {"uint", 4, 'u'},   {"uint32", 4, 'u'},
                {"float", 4, 'f'}, {"float32", 4, 'f'}, {"double", 8, 'f'}, {"float64", 8, 'f'}};
  for (const auto& e : kTypes)
    if (t == e.n) {
      size = e.s;
      kind = e.k;
      return true;
    }
  return false;
}

double readBin(const char* p, int size, char kind, bool swap) {
  unsigned char b[8];
  std::memcpy(b, p, std::size_t(size));
  if (swap) std::reverse(b, b + size);
  auto as = [&](auto v) {
    std::memcpy(&v, b, sizeof(v));
    return double(v);
  };
  if (kind == 'f') return size == 4 ? as(float{}) : as(double{});
  if (kind == 'u') {
    switch (size) {
      case 1: return as(std::uint8_t{});
      case 2: return as(std::uint16_t{});
      default: return as(std::uint32_t{});
    }
  }
  switch (size) {
    case 1: return as(std::int8_t{});
    case 2: return as(std::int16_t{});
    default: return as(std::int32_t{});
  }
}

}  // namespace

Cloud loadPly(const std::string& path, const LoadOptions& options) {
  // The vertex count first: a cloud over the point limit is refused before its data is read.
  const std::string head = detail::readFilePrefix(path, std::size_t(1) << 16);
  std::istringstream hs(head.substr(0, head.find("end_header")));
  for (std::string line; std::getline(hs, line);) {
    std::istringstream ls(line);
    std::string element, name;
    std::uint64_t count = 0;
    if (ls >> element >> name >> count && element == "element" && name == "vertex" && count > options.max_points)
      throw InputError(path, "the cloud has " + std::to_string(count) + " points, more than the limit of " +
                                 std::to_string(options.max_points) + " (--max-points; docs/RELIABILITY.md)");
  }
  return parsePly(detail::readWholeFile(path, options), path, options);
}

namespace {

/// One ascii vertex line's numbers given to its properties: a list property is its count followed by
/// that many items, all skipped (a vertex's x, y and z may come after one).
void asciiValues(const std::vector<double>& tokens, const std::vector<PlyProperty>& props, std::vector<double>& vals,
                 const std::string& path, std::uint64_t vertex) {
  vals.assign(props.size(), 0.0);
  std::size_t t = 0;
  for (std::size_t k = 0; k < props.size(); ++k) {
    if (t >= tokens.size()) throw InputError(path, "vertex " + std::to_string(vertex) + " has too few values");
    if (!props[k].list) {
      vals[k] = tokens[t++];
      continue;
    }
    const double count = tokens[t++];
    if (!(count >= 0) || count != std::floor(count) || count > double(tokens.size() - t))
      throw InputError(path, "vertex " + std::to_string(vertex) + ": list property '" + props[k].name + "' counts " +
                                 std::to_string(count) + " items, the line has " + std::to_string(tokens.size() - t));
    t += std::size_t(count);
  }
}

}  // namespace

namespace {

/// A PLY header: the format, the elements with their properties, the organized grid, the
/// FurniGraph comments, and where the data starts.
struct PlyHeader {
  PlyFormat format = PlyFormat::Ascii;
  std::vector<PlyElement> elements;
  std::uint64_t cols = 0, rows = 0;
  Pose viewpoint;
  bool known_level = false;
  std::size_t data = 0;  ///< offset of the first data byte
};

PlyFormat plyFormat(const std::string& f, const std::string& path, const std::string& where) {
  if (f == "ascii") return PlyFormat::Ascii;
  if (f == "binary_little_endian") return PlyFormat::BinaryLE;
  if (f == "binary_big_endian") return PlyFormat::BinaryBE;
  throw InputError(path, where + ": unknown format '" + f + "'");
}

PlyProperty plyProperty(std::istringstream& ls, const std::string& path, const std::string& where) {
  PlyProperty pr;
  std::string t;
  ls >> t;
  if (t == "list") {
    std::string ct, it;
    ls >> ct >> it >> pr.name;
    if (!plyType(ct, pr.count_size, pr.count_kind) || !plyType(it, pr.size, pr.kind) || pr.count_kind == 'f')
      throw InputError(path, where + ": bad list property");
    pr.list = true;
  } else {
    ls >> pr.name;
    if (!plyType(t, pr.size, pr.kind)) throw InputError(path, where + ": unknown property type '" + t + "'");
  }
  if (pr.name.empty()) throw InputError(path, where + ": property without a name");
  return pr;
}

/// A `comment` line: FurniGraph's viewpoint and level marks; anything else is only a comment.
void plyComment(std::istringstream& ls, PlyHeader& h) {
  std::string tag, what;
  ls >> tag >> what;
  if (tag != "furnigraph") return;
  if (what == "viewpoint") {
    double v[7];
    for (double& x : v) ls >> x;
    Pose pose;
    if (ls && detail::poseFrom(v, pose).empty()) h.viewpoint = pose;  // a broken comment is only a comment
  } else if (what == "level") {
    h.known_level = true;
  }
}

/// One header line after the first (`ply`).
void plyHeaderLine(const std::string& line, int line_no, const std::string& path, PlyHeader& h, bool& have_format) {
  std::istringstream ls(line);
  std::string key;
  ls >> key;
  if (key.empty()) return;
  const std::string where = "PLY header line " + std::to_string(line_no);
  if (key == "format") {
    std::string f;
    ls >> f;
    h.format = plyFormat(f, path, where);
    have_format = true;
  } else if (key == "element") {
    PlyElement e;
    std::string count;
    ls >> e.name >> count;
    auto [p, ec] = std::from_chars(count.data(), count.data() + count.size(), e.count);
    if (e.name.empty() || ec != std::errc() || p != count.data() + count.size())
      throw InputError(path, where + ": bad element line");
    h.elements.push_back(e);
  } else if (key == "property") {
    if (h.elements.empty()) throw InputError(path, where + ": property before any element");
    h.elements.back().props.push_back(plyProperty(ls, path, where));
  } else if (key == "obj_info") {
    std::string what;
    std::uint64_t v = 0;
    ls >> what >> v;
    if (what == "num_cols") h.cols = v;
    if (what == "num_rows") h.rows = v;
  } else if (key == "comment") {
    plyComment(ls, h);
  } else {
    throw InputError(path, where + ": unknown keyword '" + key + "'");
  }
}

PlyHeader parsePlyHeader(const std::string& bytes, const std::string& path) {
  if (bytes.empty()) throw InputError(path, "empty file");
  if (bytes.compare(0, 4, "ply\n") != 0 && bytes.compare(0, 5, "ply\r\n") != 0)
    throw InputError(path, "not a PLY file (it does not start with 'ply')");
  const std::size_t end_header = bytes.find("end_header");
  if (end_header == std::string::npos || end_header > (1u << 16))
    throw InputError(path, "PLY header has no end_header line (truncated?)");
  PlyHeader h;
  h.data = bytes.find('\n', end_header);
  if (h.data == std::string::npos) throw InputError(path, "PLY file ends after its header");
  ++h.data;
  std::istringstream hs(bytes.substr(0, end_header));
  std::string line;
  bool have_format = false;
  int line_no = 0;
  while (std::getline(hs, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_no > 1) plyHeaderLine(line, line_no, path, h, have_format);
  }
  if (!have_format) throw InputError(path, "PLY header has no format line");
  return h;
}

/// Which of the vertex element's properties are x, y, z, the colour and the label (-1: none).
struct VertexLayout {
  int x = -1, y = -1, z = -1, r = -1, g = -1, b = -1, a = -1, label = -1;
  bool color() const { return r >= 0 && g >= 0 && b >= 0; }
};

VertexLayout vertexLayout(const PlyElement& vertex, const std::string& path) {
  VertexLayout v;
  for (std::size_t k = 0; k < vertex.props.size(); ++k) {
    const auto& n = vertex.props[k].name;
    const int kk = int(k);
    if (vertex.props[k].list) continue;
    if (n == "x")
      v.x = kk;
    else if (n == "y")
      v.y = kk;
    else if (n == "z")
      v.z = kk;
    else if (n == "red" || n == "r" || n == "diffuse_red")
      v.r = kk;
    else if (n == "green" || n == "g" || n == "diffuse_green")
      v.g = kk;
    else if (n == "blue" || n == "b" || n == "diffuse_blue")
      v.b = kk;
    else if (n == "alpha" || n == "a")
      v.a = kk;
    else if (n == "label")
      v.label = kk;
  }
  if (v.x < 0 || v.y < 0 || v.z < 0) throw InputError(path, "the PLY vertex element has no x, y, z properties");
  return v;
}

/// Fixed-size vertex records must fit in the data (checked before allocating); an ascii vertex
/// takes at least two bytes.
void checkDataSize(const PlyHeader& h, const PlyElement& vertex, std::size_t avail, const std::string& path) {
  const std::size_t n = std::size_t(vertex.count);
  const bool fixed =
      std::none_of(vertex.props.begin(), vertex.props.end(), [](const PlyProperty& p) { return p.list; });
  std::size_t record = 0;
  for (const auto& p : vertex.props) record += std::size_t(p.size);
  if (h.format != PlyFormat::Ascii && fixed && h.elements.front().name == "vertex" && record * n > avail)
    throw InputError(path, "truncated: " + std::to_string(n) + " vertices need " + std::to_string(record * n) +
                               " bytes, " + std::to_string(avail) + " present");
  if (h.format == PlyFormat::Ascii && 2 * n > avail + 1)
    throw InputError(path, "truncated: " + std::to_string(n) + " vertices announced, the data is too short");
}

/// Reads the records of the elements up to and including the vertices into `cloud`.
class PlyData {
 public:
  PlyData(const std::string& bytes, std::size_t data, const PlyHeader& h, const VertexLayout& v,
          const std::string& path)
      : p_(bytes.data() + data), end_(bytes.data() + bytes.size()), h_(h), v_(v), path_(path) {}

  void read(const PlyElement& vertex, Cloud& cloud) {
    for (const PlyElement& e : h_.elements) {
      const bool is_vertex = &e == &vertex;
      // An element without properties holds no data, however many it counts (found by fuzz_ply: a
      // count of 10^19 before the vertices kept the reader busy for ever).
      if (e.props.empty() && !is_vertex) continue;
      for (std::uint64_t i = 0; i < e.count; ++i) {
        if (h_.format == PlyFormat::Ascii)
          asciiRecord(e, is_vertex, i);
        else
          binaryRecord(e, is_vertex, i);
        if (is_vertex) store(cloud, std::size_t(i));
      }
      if (is_vertex) break;  // elements after the vertices are not needed
    }
  }

 private:
  InputError truncated(const std::string& what) const {
    return InputError(path_, "truncated: the data ends inside " + what);
  }

  void asciiRecord(const PlyElement& e, bool is_vertex, std::uint64_t i) {
    if (p_ >= end_) throw truncated("element '" + e.name + "' #" + std::to_string(i));
    const char* eol = static_cast<const char*>(std::memchr(p_, '\n', std::size_t(end_ - p_)));
    if (!eol) eol = end_;
    if (is_vertex) {
      tokens_.clear();
      detail::forEachToken(p_, eol, [&](const char* b, const char* q) {
        double v = 0;
        auto [pp, ec] = std::from_chars(b, q, v);
        if (ec != std::errc() || pp != q)
          throw InputError(path_, "vertex " + std::to_string(i) + ": '" + std::string(b, q) + "' is not a number");
        tokens_.push_back(v);
      });
      asciiValues(tokens_, e.props, vals_, path_, i);
    }
    p_ = eol + 1;
  }

  void binaryRecord(const PlyElement& e, bool is_vertex, std::uint64_t i) {
    const bool swap = h_.format == PlyFormat::BinaryBE;
    if (is_vertex) vals_.assign(e.props.size(), 0.0);
    for (std::size_t k = 0; k < e.props.size(); ++k) {
      const PlyProperty& pr = e.props[k];
      if (pr.list) {
        if (end_ - p_ < pr.count_size) throw truncated("element '" + e.name + "'");
        const double c = readBin(p_, pr.count_size, pr.count_kind, swap);
        p_ += pr.count_size;
        const double bytes_needed = c * pr.size;
        if (!(c >= 0) || !(bytes_needed <= double(end_ - p_))) throw truncated("element '" + e.name + "'");
        p_ += std::size_t(bytes_needed);
      } else {
        if (end_ - p_ < pr.size) throw truncated("element '" + e.name + "' #" + std::to_string(i));
        if (is_vertex) vals_[k] = readBin(p_, pr.size, pr.kind, swap);
        p_ += pr.size;
      }
    }
  }

  void store(Cloud& cloud, std::size_t i) const {
    cloud.points[i] =
        Eigen::Vector3f(detail::toFloat(vals_[std::size_t(v_.x)]), detail::toFloat(vals_[std::size_t(v_.y)]),
                        detail::toFloat(vals_[std::size_t(v_.z)]));
    if (v_.color()) {
      auto c8 = [&](int k) { return std::min(detail::toUint32(vals_[std::size_t(k)]), 255u); };
      const std::uint32_t a = v_.a >= 0 ? c8(v_.a) : 255u;
      cloud.rgb[i] = (a << 24) | (c8(v_.r) << 16) | (c8(v_.g) << 8) | c8(v_.b);
    }
    if (v_.label >= 0) cloud.label[i] = detail::toUint32(vals_[std::size_t(v_.label)]);
  }

  const char* p_;
  const char* end_;
  const PlyHeader& h_;
  const VertexLayout& v_;
  const std::string& path_;
  std::vector<double> vals_, tokens_;
};

}  // namespace

Cloud parsePly(const std::string& bytes, const std::string& path, const LoadOptions& options) {
  const PlyHeader h = parsePlyHeader(bytes, path);
  auto vit = std::find_if(h.elements.begin(), h.elements.end(), [](const PlyElement& e) { return e.name == "vertex"; });
  if (vit == h.elements.end()) throw InputError(path, "PLY file has no vertex element");
  const PlyElement& vertex = *vit;
  if (vertex.count > options.max_points)
    throw InputError(path, "the cloud has " + std::to_string(vertex.count) + " points, more than the limit of " +
                               std::to_string(options.max_points) + " (--max-points; docs/RELIABILITY.md)");
  const VertexLayout v = vertexLayout(vertex, path);
  checkDataSize(h, vertex, bytes.size() - h.data, path);
  const std::size_t n = std::size_t(vertex.count);
  Cloud cloud;
  cloud.viewpoint = h.viewpoint;
  cloud.known_level = h.known_level && h.viewpoint.isIdentity();
  cloud.fields = {"x", "y", "z"};
  if (v.color()) cloud.fields.insert(cloud.fields.end(), {"red", "green", "blue"});
  if (v.label >= 0) cloud.fields.push_back("label");
  cloud.points.resize(n);
  if (v.color()) cloud.rgb.resize(n);
  if (v.label >= 0) cloud.label.resize(n);
  PlyData(bytes, h.data, h, v, path).read(vertex, cloud);
  if (h.cols > 0 && h.rows > 0 && h.cols * h.rows == n) {
    cloud.width = std::uint32_t(h.cols);
    cloud.height = std::uint32_t(h.rows);
  } else {
    cloud.width = std::uint32_t(n);
    cloud.height = 1;
  }
  detail::validateLoaded(path, cloud, options);
  return cloud;
}

void savePly(const Cloud& cloud, const std::string& path, const SaveOptions& options) {
  detail::checkSavable(cloud, path);
  const std::size_t n = cloud.size();
  const bool rgb = cloud.hasColor(), label = cloud.hasLabel();
  detail::writeOrAdd(path, options, [&](std::ostream& os) {
    const Pose& vp = cloud.viewpoint;
    os.precision(9);
    os << "ply\nformat " << (options.ply_binary ? "binary_little_endian" : "ascii") << " 1.0\n"
       << "comment written by FurniGraph\n"
       << "comment furnigraph viewpoint " << vp.translation.x() << ' ' << vp.translation.y() << ' '
       << vp.translation.z() << ' ' << vp.rotation.w() << ' ' << vp.rotation.x() << ' ' << vp.rotation.y() << ' '
       << vp.rotation.z() << "\n";
    if (cloud.known_level && vp.isIdentity()) os << "comment furnigraph level\n";
    if (cloud.organized()) os << "obj_info num_cols " << cloud.width << "\nobj_info num_rows " << cloud.height << "\n";
    os << "element vertex " << n << "\nproperty float x\nproperty float y\nproperty float z\n";
    if (rgb) os << "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n";
    if (label) os << "property uint label\n";
    os << "end_header\n";
    for (std::size_t i = 0; i < n; ++i) {
      const auto& p = cloud.points[i];
      const std::uint32_t c = rgb ? cloud.rgb[i] : 0;
      const unsigned char col[4] = {static_cast<unsigned char>(c >> 16), static_cast<unsigned char>(c >> 8),
                                    static_cast<unsigned char>(c), static_cast<unsigned char>(c >> 24)};
      if (options.ply_binary) {
        os.write(reinterpret_cast<const char*>(p.data()), 12);
        if (rgb) os.write(reinterpret_cast<const char*>(col), 4);
        if (label) os.write(reinterpret_cast<const char*>(&cloud.label[i]), 4);
      } else {
        detail::writeAsciiFloat(os, p.x());
        os << ' ';
        detail::writeAsciiFloat(os, p.y());
        os << ' ';
        detail::writeAsciiFloat(os, p.z());
        if (rgb) os << ' ' << int(col[0]) << ' ' << int(col[1]) << ' ' << int(col[2]) << ' ' << int(col[3]);
        if (label) os << ' ' << cloud.label[i];
        os << '\n';
      }
    }
  });
}

}  // namespace fg
