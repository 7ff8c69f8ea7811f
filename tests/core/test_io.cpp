#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <gtest/gtest.h>

#include "furnigraph/error.h"
#include "furnigraph/io.h"
#include "test_util.h"

namespace fg {
namespace {

using test::TempDir;
using test::writeBytes;

Cloud organizedSample() {
  Cloud c;
  c.width = 4;
  c.height = 3;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::uint32_t i = 0; i < 12; ++i) {
    if (i == 5 || i == 7)
      c.points.emplace_back(nan, nan, nan);
    else
      c.points.emplace_back(0.1f * float(i), -0.25f * float(i), 1.0f + 0.5f * float(i));
    c.rgb.push_back(0xFF000000u | (i * 20u) << 16 | (255u - i) << 8 | (i * 3u));
    c.label.push_back(i % 3);
  }
  c.viewpoint.translation = Eigen::Vector3f(0.5f, -1.0f, 1.2f);
  c.viewpoint.rotation = Eigen::Quaternionf(Eigen::AngleAxisf(0.3f, Eigen::Vector3f(1, 2, 3).normalized()));
  return c;
}

void expectSameCloud(const Cloud& a, const Cloud& b, bool compare_alpha = true) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      if (std::isnan(a.points[i][k]))
        EXPECT_TRUE(std::isnan(b.points[i][k])) << "point " << i;
      else
        EXPECT_FLOAT_EQ(a.points[i][k], b.points[i][k]) << "point " << i;
    }
  }
  ASSERT_EQ(a.rgb.size(), b.rgb.size());
  for (std::size_t i = 0; i < a.rgb.size(); ++i)
    EXPECT_EQ(compare_alpha ? a.rgb[i] : a.rgb[i] & 0xFFFFFFu, compare_alpha ? b.rgb[i] : b.rgb[i] & 0xFFFFFFu);
  EXPECT_EQ(a.label, b.label);
  EXPECT_TRUE(a.viewpoint.translation.isApprox(b.viewpoint.translation, 1e-6f));
  EXPECT_TRUE(a.viewpoint.rotation.isApprox(b.viewpoint.rotation, 1e-6f));
  EXPECT_EQ(a.known_level, b.known_level);
}

class PcdRoundTrip : public ::testing::TestWithParam<PcdEncoding> {};

TEST_P(PcdRoundTrip, OrganizedCloudWithNanColourLabelAndViewpointIsIdentical) {
  TempDir dir;
  const Cloud c = organizedSample();
  SaveOptions so;
  so.pcd_encoding = GetParam();
  LoadOptions lo;
  savePcd(c, dir.file("c.pcd"), so);
  expectSameCloud(c, loadPcd(dir.file("c.pcd"), lo));
}

TEST_P(PcdRoundTrip, UnorganizedCloudIsIdentical) {
  TempDir dir;
  Cloud c = test::levelScene(1.0f, 0.05f);
  SaveOptions so;
  so.pcd_encoding = GetParam();
  savePcd(c, dir.file("u.pcd"), so);
  const Cloud d = loadPcd(dir.file("u.pcd"));
  EXPECT_FALSE(d.organized());
  expectSameCloud(c, d);
}

// A merged object cloud has no floor left to level on; its file says it is level (Cloud::known_level).
TEST_P(PcdRoundTrip, TheLevelMarkIsKeptAndOnlyWithTheIdentityViewpoint) {
  TempDir dir;
  Cloud c = test::levelScene(1.0f, 0.05f);
  c.known_level = true;
  SaveOptions so;
  so.pcd_encoding = GetParam();
  savePcd(c, dir.file("m.pcd"), so);
  expectSameCloud(c, loadPcd(dir.file("m.pcd")));
  c.viewpoint.translation = Eigen::Vector3f(0, 0, 1);  // a sensor-frame cloud is not level as it stands
  savePcd(c, dir.file("s.pcd"), so);
  EXPECT_FALSE(loadPcd(dir.file("s.pcd")).known_level);
  c.viewpoint = Pose{};
  c.known_level = false;
  savePcd(c, dir.file("u.pcd"), so);
  EXPECT_FALSE(loadPcd(dir.file("u.pcd")).known_level);
}

INSTANTIATE_TEST_SUITE_P(AllEncodings, PcdRoundTrip,
                         ::testing::Values(PcdEncoding::Ascii, PcdEncoding::Binary, PcdEncoding::BinaryCompressed));

TEST(PlyRoundTrip, BinaryAndAsciiKeepGridColourLabelAndViewpoint) {
  TempDir dir;
  const Cloud c = organizedSample();
  for (bool binary : {true, false}) {
    SaveOptions so;
    so.ply_binary = binary;
    const std::string f = dir.file(binary ? "b.ply" : "a.ply");
    savePly(c, f, so);
    const Cloud d = loadPly(f);
    EXPECT_TRUE(d.organized());
    expectSameCloud(c, d);
  }
  Cloud m = test::levelScene(1.0f, 0.05f);
  m.known_level = true;
  savePly(m, dir.file("m.ply"));
  EXPECT_TRUE(loadPly(dir.file("m.ply")).known_level);
}

TEST(PlyReader, ReadsBigEndianAndSkipsFacesAndUnknownProperties) {
  TempDir dir;
  std::string s =
      "ply\nformat binary_big_endian 1.0\ncomment made by hand\nelement vertex 3\n"
      "property double x\nproperty double y\nproperty double z\nproperty float confidence\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  auto be = [&](auto v) {
    char b[sizeof(v)];
    std::memcpy(b, &v, sizeof(v));
    std::reverse(b, b + sizeof(v));
    s.append(b, sizeof(v));
  };
  for (int i = 0; i < 3; ++i) {
    be(double(i));
    be(double(2 * i));
    be(double(3 * i) + 0.5);
    be(float(0.9f));
  }
  s.push_back(char(3));
  for (int i = 0; i < 3; ++i) be(std::int32_t(i));
  writeBytes(dir.file("be.ply"), s);
  const Cloud c = loadPly(dir.file("be.ply"));
  ASSERT_EQ(c.size(), 3u);
  EXPECT_FLOAT_EQ(c.points[2].x(), 2.0f);
  EXPECT_FLOAT_EQ(c.points[2].y(), 4.0f);
  EXPECT_FLOAT_EQ(c.points[2].z(), 6.5f);
  EXPECT_FALSE(c.hasColor());
}

TEST(RealClouds, Office1IsOrganizedKinectWithColourAndPclViewpoint) {
  const Cloud c = loadPcd(test::dataPath("real/office1.pcd"));
  EXPECT_EQ(c.width, 640u);
  EXPECT_EQ(c.height, 480u);
  EXPECT_TRUE(c.hasColor());
  const CloudStats st = computeStats(c);
  EXPECT_GT(st.finite, 250000u);  // exact agreement with PCL is checked in test_pcl_oracle.cpp
  // VIEWPOINT 0 0 0 0 1 0 0: 180 degrees about x.
  EXPECT_NEAR(std::abs(c.viewpoint.rotation.x()), 1.0f, 1e-6f);
  EXPECT_GT(st.min.z(), 1.0f);  // camera frame: everything in front of the sensor
}

TEST(RealClouds, AsciiLaserScanWithExtraFieldsIsUnorganized) {
  const Cloud c = loadPcd(test::dataPath("real/table_scene_lms400_downsampled.pcd"));
  EXPECT_EQ(c.size(), 41049u);
  EXPECT_FALSE(c.organized());
  EXPECT_EQ(c.fields, (std::vector<std::string>{"x", "y", "z", "intensity", "distance", "sid"}));
  EXPECT_FLOAT_EQ(c.points[0].x(), -0.12531f);
  EXPECT_FLOAT_EQ(c.points[0].z(), -1.9203f);
}

TEST(RealClouds, RgbaStereoCloudKeepsColour) {
  const Cloud c = loadPcd(test::dataPath("real/table_scene_mug_stereo_textured.pcd"));
  EXPECT_TRUE(c.organized());
  ASSERT_TRUE(c.hasColor());
  std::size_t coloured = 0;
  for (auto v : c.rgb) coloured += (v & 0xFFFFFFu) != 0;
  EXPECT_GT(coloured, c.size() / 2);
}

TEST(DepthImage, TumFrameBecomesAnOrganizedCloudByThePinholeModel) {
  const DepthIntrinsics k;  // TUM defaults
  const Cloud c = loadDepthImage(test::dataPath("real/tum/TUM_depth.png"), k, test::dataPath("real/tum/TUM_color.png"));
  EXPECT_EQ(c.width, 640u);
  EXPECT_EQ(c.height, 480u);
  EXPECT_TRUE(c.hasColor());
  // Check one valid pixel against the formula.
  for (std::size_t i = 0; i < c.size(); i += 997) {
    const auto& p = c.points[i];
    if (!p.allFinite()) continue;
    const double u = double(i % 640), v = double(i / 640);
    EXPECT_NEAR(double(p.x()), (u - k.cx) * double(p.z()) / k.fx, 1e-5);
    EXPECT_NEAR(double(p.y()), (v - k.cy) * double(p.z()) / k.fy, 1e-5);
    EXPECT_GT(p.z(), 0.3f);
    EXPECT_LT(p.z(), 10.0f);
  }
  EXPECT_GT(computeStats(c).finite, 200000u);
}

// ---- Bad input: every case is an InputError whose message names the file and the problem. ----

struct BadCase {
  const char* name;
  const char* file;
  std::string bytes;
  const char* expect;  // substring of the message
};

std::string pcdHeader(const std::string& data, const std::string& wh = "WIDTH 10\nHEIGHT 1\nPOINTS 10") {
  return "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n" + wh +
         "\nVIEWPOINT 0 0 0 1 0 0 0\nDATA " + data + "\n";
}

std::string floats(std::initializer_list<float> v) {
  std::string s(v.size() * 4, '\0');
  std::memcpy(s.data(), v.begin(), s.size());
  return s;
}

std::vector<BadCase> badCases() {
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  return {
      {"Empty", "empty.pcd", "", "empty file"},
      {"WrongMagic", "magic.pcd", "\x89PNG\r\n\x1a\n garbage garbage", "not a PCD file"},
      {"TextNotPcd", "text.pcd", "hello world\nthis is not a cloud\n", "not a PCD file"},
      {"TruncatedBinary", "tb.pcd", pcdHeader("binary") + std::string(100, '\0'), "truncated"},
      {"TruncatedAscii", "ta.pcd", pcdHeader("ascii") + "1 2 3\n4 5 6\n", "truncated"},
      {"TruncatedCompressed", "tc.pcd", pcdHeader("binary_compressed") + "\x10\0\0\0\x78\0\0\0" + "abc", "truncated"},
      {"CorruptCompressed", "cc.pcd",
       pcdHeader("binary_compressed") + std::string("\x08\0\0\0\x78\0\0\0", 8) +
           std::string("\xff\xff\xff\xff\xff\xff\xff\xff", 8),
       "corrupt"},
      {"HeaderClaimsMorePoints", "more.pcd",
       pcdHeader("binary", "WIDTH 1000\nHEIGHT 1\nPOINTS 1000") + floats({1, 2, 3, 4, 5, 6}), "truncated"},
      {"AbsurdPoints", "huge.pcd",
       pcdHeader("binary", "WIDTH 4000000000\nHEIGHT 4000000000\nPOINTS 1") + floats({1, 2, 3}), "limit"},
      {"PointsMismatch", "mismatch.pcd", pcdHeader("binary", "WIDTH 10\nHEIGHT 2\nPOINTS 10") + std::string(240, 'a'),
       "POINTS 10 but WIDTH*HEIGHT = 20"},
      {"UnknownData", "data.pcd", pcdHeader("binary_zstd") + std::string(120, '\0'), "unknown PCD DATA kind"},
      {"NoXyz", "noxyz.pcd",
       "VERSION 0.7\nFIELDS a b c\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\n" +
           floats({1, 2, 3}),
       "no x, y, z"},
      {"AllNan", "nan.pcd",
       pcdHeader("binary", "WIDTH 3\nHEIGHT 1\nPOINTS 3") + floats({nan, nan, nan, nan, nan, nan, nan, nan, nan}),
       "no finite points"},
      {"InfCoordinate", "inf.pcd",
       pcdHeader("binary", "WIDTH 3\nHEIGHT 1\nPOINTS 3") + floats({1, 2, 3, 4, inf, 6, 7, 8, 9}),
       "infinite coordinate"},
      {"OnePoint", "one.pcd", pcdHeader("ascii", "WIDTH 1\nHEIGHT 1\nPOINTS 1") + "1 2 3\n", "only 1 finite point"},
      {"BadNumberAscii", "word.pcd", pcdHeader("ascii", "WIDTH 3\nHEIGHT 1\nPOINTS 3") + "1 2 3\n4 five 6\n7 8 9\n",
       "is not a number"},
      {"BadSize", "size.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nDATA binary\n",
       "SIZE '3'"},
      {"NoData", "nodata.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\n", "no DATA"},
      {"PlyWrongMagic", "magic.ply", "plx\nformat ascii 1.0\n", "not a PLY file"},
      {"PlyTruncatedBinary", "tb.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\n"
       "property float y\nproperty float z\nend_header\n" +
           floats({1, 2, 3}),
       "truncated"},
      {"PlyNoVertex", "nov.ply", "ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int v\nend_header\n",
       "no vertex element"},
      {"PlyNoEndHeader", "noend.ply", "ply\nformat ascii 1.0\nelement vertex 3\n", "end_header"},
      {"PlyAbsurdCount", "huge.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 99999999999\nproperty float x\n"
       "property float y\nproperty float z\nend_header\n" +
           floats({1, 2, 3}),
       "limit"},
      {"PngNotAnImage", "depth.png", "definitely not a png", "cannot decode"},
      {"UnknownExtension", "cloud.xyz", "1 2 3\n", "unknown file kind"},
  };
}

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, IsRefusedWithAMessageNamingTheFileAndTheProblem) {
  TempDir dir;
  const BadCase& c = GetParam();
  const std::string path = dir.file(c.file);
  writeBytes(path, c.bytes);
  try {
    (void)loadCloud(path);
    FAIL() << "no error for " << c.name;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(c.file), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.expect), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
  }
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadInput, ::testing::ValuesIn(badCases()),
                         [](const ::testing::TestParamInfo<BadCase>& i) { return std::string(i.param.name); });

TEST(BadInputPaths, MissingFileAndDirectoryAreClearErrors) {
  TempDir dir;
  EXPECT_THROW(
      {
        try {
          (void)loadCloud(dir.file("missing.pcd"));
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos);
          throw;
        }
      },
      InputError);
  std::filesystem::create_directory(dir.file("folder.pcd"));
  try {
    (void)loadCloud(dir.file("folder.pcd"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos);
  }
}

TEST(BadInputPaths, EightBitPngIsNotADepthImage) {
  TempDir dir;
  // A valid 1x1 8-bit greyscale PNG.
  const unsigned char png[] = {0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48,
                               0x44, 0x52, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x00, 0x00, 0x00,
                               0x00, 0x3a, 0x7e, 0x9b, 0x55, 0x00, 0x00, 0x00, 0x0a, 0x49, 0x44, 0x41, 0x54, 0x78,
                               0x9c, 0x63, 0x60, 0x00, 0x00, 0x00, 0x02, 0x00, 0x01, 0x48, 0xaf, 0xa4, 0x71, 0x00,
                               0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
  writeBytes(dir.file("grey.png"), std::string(reinterpret_cast<const char*>(png), sizeof(png)));
  try {
    (void)loadDepthImage(dir.file("grey.png"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("16-bit"), std::string::npos) << e.what();
  }
}

TEST(AtomicWrite, RefusesToOverwriteAndLeavesTheOldFileIntact) {
  TempDir dir;
  const std::string f = dir.file("keep.pcd");
  writeBytes(f, "precious");
  EXPECT_THROW(savePcd(organizedSample(), f), InputError);
  std::ifstream in(f);
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(s, "precious");
  SaveOptions so;
  so.overwrite = true;
  savePcd(organizedSample(), f, so);
  EXPECT_EQ(loadPcd(f).size(), 12u);
}

TEST(AtomicWrite, AFailingWriterLeavesNothingBehind) {
  TempDir dir;
  const std::string f = dir.file("out.json");
  EXPECT_THROW(writeFileAtomically(f, false,
                                   [](std::ostream& os) {
                                     os << "half";
                                     throw OutputError("out.json", "simulated failure");
                                   }),
               OutputError);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path())) << "no temporary or partial file may remain";
}

TEST(AtomicWrite, MissingFolderIsAnOutputError) {
  TempDir dir;
  EXPECT_THROW(savePcd(organizedSample(), dir.file("no/such/dir/x.pcd")), OutputError);
}

}  // namespace
}  // namespace fg

namespace fg {
namespace {

Cloud cloudOf(std::vector<Eigen::Vector3f> pts) {
  Cloud c;
  c.points = std::move(pts);
  c.width = std::uint32_t(c.points.size());
  return c;
}

/// A 4 x 3 m floor and a 0.8 m box standing on it (every side sampled), times `scale`.
Cloud roomWithBox(float scale) {
  std::vector<Eigen::Vector3f> p;
  for (int i = 0; i < 80; ++i)
    for (int j = 0; j < 60; ++j) p.emplace_back(-2 + 4 * i / 79.f, -1.5f + 3 * j / 59.f, 0);
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) {
      const float u = -0.4f + 0.8f * i / 19.f, v = 0.8f * j / 19.f;
      p.emplace_back(u, -0.4f, v);
      p.emplace_back(0.4f, u, v);
      p.emplace_back(u, -0.4f + 0.8f * j / 19.f, 0.8f);
    }
  for (auto& q : p) q *= scale;
  return cloudOf(p);
}

TEST(Geometry, AUsableRoomHasNoProblem) {
  EXPECT_EQ(geometryProblem(roomWithBox(1.0f)), "");
  // NaN points (missing returns) are ignored.
  Cloud c = roomWithBox(1.0f);
  c.points.emplace_back(std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f);
  c.width += 1;
  EXPECT_EQ(geometryProblem(c), "");
}

TEST(Geometry, ASpotALineAndAPlaneAreRefused) {
  EXPECT_NE(
      geometryProblem(cloudOf(std::vector<Eigen::Vector3f>(1000, Eigen::Vector3f(0.2f, 0.3f, 1.5f)))).find("same spot"),
      std::string::npos);
  std::vector<Eigen::Vector3f> line, plane, tilted;
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.001f);
  for (int i = 0; i < 500; ++i) line.emplace_back(0.01f * i, 0.5f + 0.02f * i + noise(rng), 1.0f + noise(rng));
  for (int i = 0; i < 50; ++i)
    for (int j = 0; j < 50; ++j) {
      plane.emplace_back(0.05f * i, 0.05f * j, noise(rng));
      tilted.emplace_back(0.05f * i, 0.05f * j, 0.05f * j + noise(rng));  // a 45-degree plane
    }
  EXPECT_NE(geometryProblem(cloudOf(line)).find("one line"), std::string::npos) << geometryProblem(cloudOf(line));
  EXPECT_NE(geometryProblem(cloudOf(plane)).find("one plane"), std::string::npos);
  EXPECT_NE(geometryProblem(cloudOf(tilted)).find("one plane"), std::string::npos);
  // Anything standing 2 cm off the plane makes it a scene.
  plane.emplace_back(1.0f, 1.0f, 0.02f);
  EXPECT_EQ(geometryProblem(cloudOf(plane)), "");
}

TEST(Geometry, MillimetresAndFarOutliersAreRefused) {
  const std::string mm = geometryProblem(roomWithBox(1000.0f));
  EXPECT_NE(mm.find("millimetres"), std::string::npos) << mm;
  EXPECT_NE(mm.find("4000 units"), std::string::npos) << mm;
  Cloud far = roomWithBox(1.0f);
  far.points.emplace_back(0.f, 0.f, 2.0e6f);
  far.width += 1;
  const std::string f = geometryProblem(far);
  EXPECT_NE(f.find("2000 km"), std::string::npos) << f;
  EXPECT_NE(f.find("point " + std::to_string(far.size() - 1)), std::string::npos) << f;
  // 300 m away is no problem (a long corridor seen by a laser).
  far.points.back() = Eigen::Vector3f(0.f, 0.f, 300.f);
  EXPECT_EQ(geometryProblem(far), "");
}

TEST(Geometry, RequireUsableGeometryNamesTheSource) {
  try {
    requireUsableGeometry(cloudOf(std::vector<Eigen::Vector3f>(10, Eigen::Vector3f::Zero())), "spot.pcd");
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("spot.pcd"), std::string::npos);
  }
}

TEST(ParseFromMemory, TheSameChecksAsTheFileReaders) {
  const std::string ascii =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n0 0 1\n1 0 1\n0 1 1\n";
  const Cloud c = parsePcd(ascii, "mem.pcd");
  ASSERT_EQ(c.size(), 3u);
  EXPECT_FLOAT_EQ(c.points[1].x(), 1.0f);
  EXPECT_THROW(parsePcd(ascii.substr(0, ascii.size() - 8), "mem.pcd"), InputError);
  EXPECT_THROW(parsePcd("", "mem.pcd"), InputError);
  EXPECT_THROW(parsePly("", "mem.ply"), InputError);
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n0 0 1\n1 0 1\n0 1 1\n";
  EXPECT_EQ(parsePly(ply, "mem.ply").size(), 3u);
}

TEST(ParseFromMemory, AViewpointAtTheSizeBoundReadsBackAfterASave) {
  // 1e30 passes the bound; the float it becomes, written back, must pass it too.
  TempDir dir;
  const std::string pcd =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n"
      "VIEWPOINT 1e30 0 -1e30 1 0 0 0\nPOINTS 3\nDATA ascii\n0 0 1\n1 0 1\n0 1 1\n";
  const Cloud c = parsePcd(pcd, "bound.pcd");
  savePcd(c, dir.file("again.pcd"));
  EXPECT_EQ(loadPcd(dir.file("again.pcd")).viewpoint.translation, c.viewpoint.translation);
  EXPECT_THROW(parsePcd(std::string(pcd).replace(pcd.find("1e30"), 4, "1.0001e30"), "over.pcd"), InputError);
}

TEST(PointLimit, AHeaderOverTheLimitIsRefusedBeforeTheDataIsRead) {
  TempDir dir;
  // A sparse file: the header promises 30 million points and the size matches; nothing is read.
  const std::string f = dir.file("big.pcd");
  {
    std::ofstream out(f, std::ios::binary);
    out << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 30000000\nHEIGHT 1\n"
           "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 30000000\nDATA binary\n";
  }
  std::filesystem::resize_file(f, std::filesystem::file_size(f) + 12ull * 30000000ull);
  try {
    (void)loadPcd(f);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("limit of 20000000"), std::string::npos) << e.what();
  }
  const std::string p = dir.file("big.ply");
  {
    std::ofstream out(p, std::ios::binary);
    out << "ply\nformat binary_little_endian 1.0\nelement vertex 30000000\nproperty float x\nproperty float y\n"
           "property float z\nend_header\n";
  }
  std::filesystem::resize_file(p, std::filesystem::file_size(p) + 12ull * 30000000ull);
  EXPECT_THROW((void)loadPly(p), InputError);
}

}  // namespace
}  // namespace fg
