// PCD reader and writer (PCD v0.7: ascii, binary, binary_compressed).
//
// Why not pcl::PCDReader: Debian's libpcl_io links 29 VTK libraries, and core must stay free of
// VTK (docs/ARCHITECTURE.md). The format is small; this reader validates the header against the
// file size before it allocates anything, so that a truncated file or an absurd POINTS count is
// a clear error, not a crash or a huge allocation. LZF is liblzf, the same codec PCL uses.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <ostream>
#include <sstream>

#include <lzf.h>

#include "furnigraph/error.h"
#include "furnigraph/io.h"
#include "io_detail.h"

namespace fg {
namespace {

struct PcdField {
  std::string name;
  int size = 4;
  char type = 'F';
  std::uint32_t count = 1;
  std::size_t offset = 0;  // byte offset within a point (binary) / first column (ascii)
};

struct PcdHeader {
  std::vector<PcdField> fields;
  std::uint64_t width = 0, height = 1, points = 0;
  bool has_points = false;
  Pose viewpoint;
  bool known_level = false;  // a `# furnigraph level` comment line
  std::string data;
  std::size_t data_offset = 0;  // first byte after the DATA line
  std::size_t point_step = 0;
  std::size_t columns = 0;  // ascii tokens per point
};

std::vector<std::string> splitWords(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream is(line);
  for (std::string w; is >> w;) out.push_back(w);
  return out;
}

bool parseUint(const std::string& s, std::uint64_t& v) {
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size();
}

bool parseFloatToken(const char* b, const char* e, double& v) {
  // from_chars handles "nan", "inf" and plain decimals; PCL writes "nan".
  auto [p, ec] = std::from_chars(b, e, v);
  return ec == std::errc() && p == e;
}

/// Each field's size, type, count and offset from the header's SIZE, TYPE and COUNT lists, and the
/// point's size (binary) or column count (ascii).
void layoutFields(const std::string& path, const std::vector<std::string>& sizes, const std::vector<std::string>& types,
                  const std::vector<std::string>& counts, PcdHeader& h) {
  const std::size_t nf = h.fields.size();
  if (sizes.size() != nf || types.size() != nf || (!counts.empty() && counts.size() != nf))
    throw InputError(path, "PCD header: FIELDS, SIZE, TYPE and COUNT do not have the same number of entries");
  std::size_t offset = 0, column = 0;
  for (std::size_t i = 0; i < nf; ++i) {
    PcdField& f = h.fields[i];
    std::uint64_t s = 0, c = 1;
    if (!parseUint(sizes[i], s) || (s != 1 && s != 2 && s != 4 && s != 8))
      throw InputError(path, "PCD header: field '" + f.name + "' has SIZE '" + sizes[i] + "' (expected 1, 2, 4 or 8)");
    if (types[i].size() != 1 || std::string("IUF").find(types[i][0]) == std::string::npos)
      throw InputError(path, "PCD header: field '" + f.name + "' has TYPE '" + types[i] + "' (expected I, U or F)");
    if (!counts.empty() && (!parseUint(counts[i], c) || c == 0 || c > 4096))
      throw InputError(path, "PCD header: field '" + f.name + "' has COUNT '" + counts[i] + "'");
    f.size = int(s);
    f.type = types[i][0];
    f.count = std::uint32_t(c);
    if (f.type == 'F' && f.size != 4 && f.size != 8)
      throw InputError(path, "PCD header: float field '" + f.name + "' has SIZE " + sizes[i]);
    f.offset = h.data == "ascii" ? column : offset;
    offset += std::size_t(s * c);
    column += std::size_t(c);
  }
  h.point_step = offset;
  h.columns = column;
}

/// The cloud's size against the limits: points within --max-points, WIDTH*HEIGHT = POINTS, x y z
/// present, and no more data announced than a file within the limits may hold.
void checkSize(const std::string& path, const LoadOptions& opt, PcdHeader& h) {
  if (h.width == 0 || h.height == 0) throw InputError(path, "PCD header: WIDTH or HEIGHT is 0 (no points)");
  if (h.width > opt.max_points || h.height > opt.max_points || h.height > opt.max_points / h.width)
    throw InputError(path, "the cloud has " + std::to_string(h.width) + "x" + std::to_string(h.height) +
                               " points, more than the limit of " + std::to_string(opt.max_points) +
                               " (--max-points; docs/RELIABILITY.md)");
  const std::uint64_t wh = h.width * h.height;
  if (!h.has_points) h.points = wh;
  if (h.points != wh)
    throw InputError(path,
                     "PCD header: POINTS " + std::to_string(h.points) + " but WIDTH*HEIGHT = " + std::to_string(wh));
  auto has = [&](const char* n) {
    return std::any_of(h.fields.begin(), h.fields.end(), [&](const PcdField& f) { return f.name == n; });
  };
  if (!has("x") || !has("y") || !has("z")) throw InputError(path, "the cloud has no x, y, z fields");
  // The data's size is bounded like the file's (detail::maxFileBytes): a few hundred bytes of header
  // may not announce gigabytes (COUNT 4096 on many fields).
  if (const std::uint64_t data = h.points * h.point_step;
      h.point_step > 0 && (data / h.point_step != h.points || data > detail::maxFileBytes(opt)))
    throw InputError(path, "the header announces " + std::to_string(h.points) + " points of " +
                               std::to_string(h.point_step) +
                               " bytes, more data than a cloud within the limits may have (" +
                               std::to_string(detail::maxFileBytes(opt) >> 20) + " MiB; docs/RELIABILITY.md)");
}

PcdHeader parseHeader(const std::string& path, const std::string& bytes, const LoadOptions& opt) {
  PcdHeader h;
  std::vector<std::string> sizes, types, counts;
  bool have_fields = false, have_width = false, have_data = false;
  std::size_t pos = 0;
  int line_no = 0;
  constexpr std::size_t kMaxHeader = 1 << 16;
  while (pos < bytes.size() && !have_data) {
    if (pos > kMaxHeader) throw InputError(path, "the PCD header is longer than 64 KiB; not a PCD file?");
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) eol = bytes.size();
    if (eol - pos > 4096) {
      if (!have_fields) throw InputError(path, "not a PCD file (no PCD header at its start)");
      throw InputError(path, "PCD header line " + std::to_string(line_no + 1) + " is longer than 4096 bytes");
    }
    std::string line = bytes.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line[0] == '#') {
      const auto c = splitWords(line.substr(1));
      if (c.size() == 2 && c[0] == "furnigraph" && c[1] == "level") h.known_level = true;
      continue;
    }
    auto w = splitWords(line);
    if (w.empty()) continue;
    const std::string& key = w[0];
    auto need = [&](std::size_t n) {
      if (w.size() < n + 1)
        throw InputError(path, "PCD header line " + std::to_string(line_no) + " (" + key + ") has too few values");
    };
    if (!have_fields && key != "VERSION" && key != "FIELDS" && key != "COLUMNS")
      throw InputError(path, "not a PCD file (its header does not start with VERSION or FIELDS)");
    if (key == "VERSION") {
      continue;
    } else if (key == "FIELDS" || key == "COLUMNS") {
      need(1);
      h.fields.clear();
      for (std::size_t i = 1; i < w.size(); ++i) h.fields.push_back(PcdField{w[i]});
      have_fields = true;
    } else if (key == "SIZE") {
      sizes.assign(w.begin() + 1, w.end());
    } else if (key == "TYPE") {
      types.assign(w.begin() + 1, w.end());
    } else if (key == "COUNT") {
      counts.assign(w.begin() + 1, w.end());
    } else if (key == "WIDTH") {
      need(1);
      if (!parseUint(w[1], h.width)) throw InputError(path, "PCD header: WIDTH '" + w[1] + "' is not a whole number");
      have_width = true;
    } else if (key == "HEIGHT") {
      need(1);
      if (!parseUint(w[1], h.height)) throw InputError(path, "PCD header: HEIGHT '" + w[1] + "' is not a whole number");
    } else if (key == "POINTS") {
      need(1);
      if (!parseUint(w[1], h.points)) throw InputError(path, "PCD header: POINTS '" + w[1] + "' is not a whole number");
      h.has_points = true;
    } else if (key == "VIEWPOINT") {
      need(7);
      double v[7];
      for (int i = 0; i < 7; ++i) {
        const std::string& t = w[static_cast<std::size_t>(i) + 1];
        if (!parseFloatToken(t.data(), t.data() + t.size(), v[i]) || !std::isfinite(v[i]))
          throw InputError(path, "PCD header: VIEWPOINT value '" + t + "' is not a finite number");
      }
      if (const std::string why = detail::poseFrom(v, h.viewpoint); !why.empty())
        throw InputError(path, "PCD header: VIEWPOINT has " + why);
    } else if (key == "DATA") {
      need(1);
      h.data = w[1];
      have_data = true;
      h.data_offset = std::min(pos, bytes.size());
    } else {
      throw InputError(path, "PCD header line " + std::to_string(line_no) + ": unknown keyword '" + key + "'");
    }
  }
  if (bytes.empty()) throw InputError(path, "empty file");
  if (!have_fields) throw InputError(path, "not a PCD file (no FIELDS line)");
  if (!have_data) throw InputError(path, "PCD header has no DATA line (truncated header?)");
  if (!have_width) throw InputError(path, "PCD header has no WIDTH");
  if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed")
    throw InputError(path, "unknown PCD DATA kind '" + h.data + "' (expected ascii, binary or binary_compressed)");
  layoutFields(path, sizes, types, counts, h);
  checkSize(path, opt, h);
  return h;
}

template <class T>
T loadAs(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

double readScalar(const char* p, const PcdField& f) {
  switch (f.type) {
    case 'F': return f.size == 4 ? double(loadAs<float>(p)) : loadAs<double>(p);
    case 'U':
      switch (f.size) {
        case 1: return double(loadAs<std::uint8_t>(p));
        case 2: return double(loadAs<std::uint16_t>(p));
        case 4: return double(loadAs<std::uint32_t>(p));
        default: return double(loadAs<std::uint64_t>(p));
      }
    default:
      switch (f.size) {
        case 1: return double(loadAs<std::int8_t>(p));
        case 2: return double(loadAs<std::int16_t>(p));
        case 4: return double(loadAs<std::int32_t>(p));
        default: return double(loadAs<std::int64_t>(p));
      }
  }
}

const PcdField* findField(const PcdHeader& h, const char* name) {
  for (const auto& f : h.fields)
    if (f.name == name) return &f;
  return nullptr;
}

/// Fills `cloud` from field-major (`soa` = true, binary_compressed) or point-major data.
void decodeBinary(const std::string& path, const PcdHeader& h, const char* data, bool soa, Cloud& cloud) {
  const std::size_t n = std::size_t(h.points);
  const PcdField* fx = findField(h, "x");
  const PcdField* fy = findField(h, "y");
  const PcdField* fz = findField(h, "z");
  const PcdField* frgb = findField(h, "rgb");
  if (!frgb) frgb = findField(h, "rgba");
  if (frgb && frgb->size != 4) frgb = nullptr;
  const PcdField* flabel = findField(h, "label");
  if (flabel && (flabel->type == 'F' || flabel->size != 4)) flabel = nullptr;
  // Start of a field's value for point i.
  std::vector<std::size_t> soa_base(h.fields.size());
  std::size_t acc = 0;
  for (std::size_t k = 0; k < h.fields.size(); ++k) {
    soa_base[k] = acc;
    acc += n * std::size_t(h.fields[k].size) * h.fields[k].count;
  }
  auto at = [&](const PcdField* f, std::size_t i) -> const char* {
    if (!soa) return data + i * h.point_step + f->offset;
    const std::size_t k = std::size_t(f - h.fields.data());
    return data + soa_base[k] + i * std::size_t(f->size) * f->count;
  };
  cloud.points.resize(n);
  if (frgb) cloud.rgb.resize(n);
  if (flabel) cloud.label.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector3f p(detail::toFloat(readScalar(at(fx, i), *fx)), detail::toFloat(readScalar(at(fy, i), *fy)),
                      detail::toFloat(readScalar(at(fz, i), *fz)));
    cloud.points[i] = p;
    if (frgb) cloud.rgb[i] = loadAs<std::uint32_t>(at(frgb, i));
    if (flabel) cloud.label[i] = loadAs<std::uint32_t>(at(flabel, i));
  }
  (void)path;
}

void decodeAscii(const std::string& path, const PcdHeader& h, const std::string& bytes, Cloud& cloud) {
  const std::size_t n = std::size_t(h.points);
  const PcdField* fx = findField(h, "x");
  const PcdField* fy = findField(h, "y");
  const PcdField* fz = findField(h, "z");
  const PcdField* frgb = findField(h, "rgb");
  if (!frgb) frgb = findField(h, "rgba");
  const PcdField* flabel = findField(h, "label");
  if (flabel && flabel->type == 'F') flabel = nullptr;
  // Every point needs at least 2 bytes per column ("0 "): refuse a header that promises more
  // points than the file could hold before allocating for them.
  const std::size_t avail = bytes.size() - h.data_offset;
  if (h.columns * 2 * n > avail + 1)
    throw InputError(path, "truncated: the header promises " + std::to_string(n) + " points but the data is only " +
                               std::to_string(avail) + " bytes");
  cloud.points.resize(n);
  if (frgb) cloud.rgb.resize(n);
  if (flabel) cloud.label.resize(n);
  std::vector<std::pair<const char*, const char*>> tok(h.columns);
  const char* p = bytes.data() + h.data_offset;
  const char* end = bytes.data() + bytes.size();
  std::size_t i = 0;
  while (i < n && p < end) {
    const char* eol = static_cast<const char*>(std::memchr(p, '\n', std::size_t(end - p)));
    if (!eol) eol = end;
    std::size_t k = 0;
    detail::forEachToken(p, eol, [&](const char* b, const char* e) {
      if (k < h.columns) tok[k] = {b, e};
      ++k;
    });
    p = eol + 1;
    if (k == 0) continue;  // blank line
    if (k != h.columns)
      throw InputError(path, "point " + std::to_string(i) + " has " + std::to_string(k) + " values, the header says " +
                                 std::to_string(h.columns));
    double v[3];
    const PcdField* xyz[3] = {fx, fy, fz};
    for (int a = 0; a < 3; ++a)
      if (!parseFloatToken(tok[xyz[a]->offset].first, tok[xyz[a]->offset].second, v[a]))
        throw InputError(path, "point " + std::to_string(i) + ": '" +
                                   std::string(tok[xyz[a]->offset].first, tok[xyz[a]->offset].second) +
                                   "' is not a number");
    cloud.points[i] = Eigen::Vector3f(detail::toFloat(v[0]), detail::toFloat(v[1]), detail::toFloat(v[2]));
    if (frgb) {
      double c = 0;
      const auto& t = tok[frgb->offset];
      if (!parseFloatToken(t.first, t.second, c))
        throw InputError(
            path, "point " + std::to_string(i) + ": colour '" + std::string(t.first, t.second) + "' is not a number");
      if (frgb->type == 'F') {  // PCL writes the packed float's value
        const float cf = detail::toFloat(c);
        std::memcpy(&cloud.rgb[i], &cf, 4);
      } else {
        cloud.rgb[i] = detail::toUint32(c);
      }
    }
    if (flabel) {
      double l = 0;
      const auto& t = tok[flabel->offset];
      if (parseFloatToken(t.first, t.second, l)) cloud.label[i] = detail::toUint32(l);
    }
    ++i;
  }
  if (i < n)
    throw InputError(path, "truncated: the header promises " + std::to_string(n) + " points but the file holds " +
                               std::to_string(i));
}

}  // namespace

Cloud loadPcd(const std::string& path, const LoadOptions& options) {
  // The header first: a cloud over the point limit is refused before its data is read.
  (void)parseHeader(path, detail::readFilePrefix(path, (std::size_t(1) << 16) + 8192), options);
  return parsePcd(detail::readWholeFile(path, options), path, options);
}

Cloud parsePcd(const std::string& bytes, const std::string& path, const LoadOptions& options) {
  if (bytes.empty()) throw InputError(path, "empty file");
  PcdHeader h = parseHeader(path, bytes, options);
  Cloud cloud;
  cloud.width = std::uint32_t(h.width);
  cloud.height = std::uint32_t(h.height);
  cloud.viewpoint = h.viewpoint;
  cloud.known_level = h.known_level && h.viewpoint.isIdentity();
  for (const auto& f : h.fields) cloud.fields.push_back(f.name);
  const std::size_t avail = bytes.size() - h.data_offset;
  const std::size_t need = std::size_t(h.points) * h.point_step;
  if (h.data == "binary") {
    if (need > avail)
      throw InputError(path, "truncated: the header promises " + std::to_string(h.points) + " points (" +
                                 std::to_string(need) + " bytes) but only " + std::to_string(avail) +
                                 " bytes of data follow");
    decodeBinary(path, h, bytes.data() + h.data_offset, false, cloud);
  } else if (h.data == "binary_compressed") {
    if (avail < 8) throw InputError(path, "truncated: binary_compressed data has no size header");
    const auto compressed = loadAs<std::uint32_t>(bytes.data() + h.data_offset);
    const auto uncompressed = loadAs<std::uint32_t>(bytes.data() + h.data_offset + 4);
    if (uncompressed != need)
      throw InputError(path, "binary_compressed data unpacks to " + std::to_string(uncompressed) +
                                 " bytes but the header needs " + std::to_string(need));
    if (compressed > avail - 8)
      throw InputError(path, "truncated: " + std::to_string(compressed) + " compressed bytes announced, " +
                                 std::to_string(avail - 8) + " present");
    // LZF turns at most 3 bytes into 264 (a back reference of the longest length): checked before
    // anything is allocated for the unpacked data.
    if (std::uint64_t(need) > 88 * std::uint64_t(compressed) + 32)
      throw InputError(path, "binary_compressed data: " + std::to_string(compressed) + " bytes cannot unpack to " +
                                 std::to_string(need) + " (LZF packs at most 88 to 1); the file is corrupt");
    std::string raw(need, '\0');
    const unsigned got = lzf_decompress(bytes.data() + h.data_offset + 8, compressed, raw.data(), unsigned(need));
    if (got != need) throw InputError(path, "binary_compressed data is corrupt (LZF decompression failed)");
    decodeBinary(path, h, raw.data(), true, cloud);
  } else {
    decodeAscii(path, h, bytes, cloud);
  }
  detail::validateLoaded(path, cloud, options);
  return cloud;
}

void savePcd(const Cloud& cloud, const std::string& path, const SaveOptions& options) {
  detail::checkSavable(cloud, path);
  const std::size_t n = cloud.size();
  const bool rgb = cloud.hasColor(), label = cloud.hasLabel();
  detail::writeOrAdd(path, options, [&](std::ostream& os) {
    const Pose& vp = cloud.viewpoint;
    const char* data = options.pcd_encoding == PcdEncoding::Ascii    ? "ascii"
                       : options.pcd_encoding == PcdEncoding::Binary ? "binary"
                                                                     : "binary_compressed";
    os << "# .PCD v0.7 - Point Cloud Data file format (written by FurniGraph)\n";
    if (cloud.known_level && vp.isIdentity()) os << "# furnigraph level\n";
    os << "VERSION 0.7\n"
       << "FIELDS x y z" << (rgb ? " rgb" : "") << (label ? " label" : "") << "\n"
       << "SIZE 4 4 4" << (rgb ? " 4" : "") << (label ? " 4" : "") << "\n"
       << "TYPE F F F" << (rgb ? " U" : "") << (label ? " U" : "") << "\n"
       << "COUNT 1 1 1" << (rgb ? " 1" : "") << (label ? " 1" : "") << "\n"
       << "WIDTH " << cloud.width << "\nHEIGHT " << cloud.height << "\n";
    os.precision(9);
    os << "VIEWPOINT " << vp.translation.x() << ' ' << vp.translation.y() << ' ' << vp.translation.z() << ' '
       << vp.rotation.w() << ' ' << vp.rotation.x() << ' ' << vp.rotation.y() << ' ' << vp.rotation.z() << "\n"
       << "POINTS " << n << "\nDATA " << data << "\n";
    if (options.pcd_encoding == PcdEncoding::Ascii) {
      for (std::size_t i = 0; i < n; ++i) {
        const auto& p = cloud.points[i];
        detail::writeAsciiFloat(os, p.x());
        os << ' ';
        detail::writeAsciiFloat(os, p.y());
        os << ' ';
        detail::writeAsciiFloat(os, p.z());
        if (rgb) os << ' ' << cloud.rgb[i];
        if (label) os << ' ' << cloud.label[i];
        os << '\n';
      }
      return;
    }
    const std::size_t step = 12 + (rgb ? 4 : 0) + (label ? 4 : 0);
    std::string buf(n * step, '\0');
    if (options.pcd_encoding == PcdEncoding::Binary) {
      for (std::size_t i = 0; i < n; ++i) {
        char* q = buf.data() + i * step;
        std::memcpy(q, cloud.points[i].data(), 12);
        if (rgb) std::memcpy(q + 12, &cloud.rgb[i], 4);
        if (label) std::memcpy(q + 12 + (rgb ? 4 : 0), &cloud.label[i], 4);
      }
      os.write(buf.data(), std::streamsize(buf.size()));
      return;
    }
    // binary_compressed: field-major, then LZF.
    char* q = buf.data();
    for (int a = 0; a < 3; ++a)
      for (std::size_t i = 0; i < n; ++i, q += 4) std::memcpy(q, &cloud.points[i][a], 4);
    if (rgb) {
      std::memcpy(q, cloud.rgb.data(), 4 * n);
      q += 4 * n;
    }
    if (label) std::memcpy(q, cloud.label.data(), 4 * n);
    std::string out(buf.size() + buf.size() / 16 + 64, '\0');
    unsigned c = buf.empty() ? 0 : lzf_compress(buf.data(), unsigned(buf.size()), out.data(), unsigned(out.size()));
    if (c == 0 && !buf.empty()) throw OutputError(path, "LZF compression failed");
    const std::uint32_t sizes[2] = {c, std::uint32_t(buf.size())};
    os.write(reinterpret_cast<const char*>(sizes), 8);
    os.write(out.data(), std::streamsize(c));
  });
}

}  // namespace fg
