// The attacks of docs/RELIABILITY.md "Attacks the tests keep": text from outside, writes that race or meet
// odd files, size fields that announce too much, parameters at their bounds, the assignment's cost.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>
#include <string>

#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "furnigraph/author.h"
#include "furnigraph/components.h"
#include "furnigraph/detect.h"
#include "furnigraph/error.h"
#include "furnigraph/evaluate.h"
#include "furnigraph/graph.h"
#include "furnigraph/io.h"
#include "furnigraph/level.h"
#include "furnigraph/model.h"
#include "furnigraph/register.h"
#include "furnigraph/segment.h"
#include "furnigraph/sim/generate.h"
#include "furnigraph/sim/sensor.h"
#include "furnigraph/similarity.h"
#include "furnigraph/text.h"
#include "test_util.h"

namespace fg {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void writeText(const std::string& path, const std::string& text) {
  writeFileAtomically(path, true, [&](std::ostream& os) { os << text; });
}

std::vector<std::string> hiddenFiles(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string()[0] == '.') out.push_back(e.path().filename().string());
  return out;
}

TEST(Text, PrintableEscapesControlCharactersAndBrokenUtf8Only) {
  EXPECT_EQ(printable("plain caf\xC3\xA9 \xE2\x82\xAC"), "plain caf\xC3\xA9 \xE2\x82\xAC");
  EXPECT_EQ(printable("a\nb\tc\x1b[31m"), "a\\x0Ab\\x09c\\x1B[31m");
  EXPECT_EQ(printable("bad\xFF.pcd"), "bad\\xFF.pcd");
  EXPECT_EQ(printable("\xC0\xAF"), "\\xC0\\xAF");           // an overlong '/'
  EXPECT_EQ(printable("\xED\xA0\x80"), "\\xED\\xA0\\x80");  // a surrogate
  EXPECT_EQ(printable("\xE2\x82"), "\\xE2\\x82");           // cut short
  EXPECT_EQ(printable(std::string("a\0b", 3)), "a\\x00b");
  EXPECT_TRUE(isValidUtf8(printable("\xFF\xFE\x80 \xF4\x90\x80\x80")));
  EXPECT_FALSE(isValidUtf8("\xF4\x90\x80\x80"));  // beyond U+10FFFF
  EXPECT_TRUE(isValidUtf8("\xF0\x9F\x98\x80"));
}

TEST(Text, ErrorMessagesAreOneLineOfValidUtf8) {
  const InputError e("view\n01\xFF.pcd", "unknown keyword '\x1b[2J'");
  EXPECT_STREQ(e.what(), "view\\x0A01\\xFF.pcd: unknown keyword '\\x1B[2J'");
  EXPECT_EQ(e.subject(), "view\\x0A01\\xFF.pcd");
}

TEST(Text, PlainNames) {
  EXPECT_EQ(plainNameProblem("chair"), "");
  EXPECT_EQ(plainNameProblem("caf\xC3\xA9 2"), "");
  EXPECT_NE(plainNameProblem(""), "");
  EXPECT_NE(plainNameProblem("."), "");
  EXPECT_NE(plainNameProblem(".."), "");
  EXPECT_NE(plainNameProblem("../victim"), "");
  EXPECT_NE(plainNameProblem("a/b"), "");
  EXPECT_NE(plainNameProblem("a\nb"), "");
  EXPECT_NE(plainNameProblem("\xFF"), "");
  EXPECT_NE(plainNameProblem(std::string(201, 'a')), "");
}

TEST(Output, AFileMadeMeanwhileIsNeverReplaced) {
  TempDir d;
  const std::string f = d.file("r.pcd");
  OutputSet set;
  set.add(f, false, [](std::ostream& os) { os << "ours"; });
  writeText(f, "theirs");  // another program, after our check and before our commit
  try {
    set.commit();
    FAIL() << "commit replaced a file made meanwhile";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("while this command ran"), std::string::npos) << e.what();
  }
  EXPECT_EQ(slurp(f), "theirs");
  EXPECT_TRUE(hiddenFiles(d.path()).empty());
}

TEST(Output, ASetThatMeetsAFileMadeMeanwhileTakesBackWhatItPlaced) {
  TempDir d;
  OutputSet set;
  set.add(d.file("a.json"), false, [](std::ostream& os) { os << "a"; });
  set.add(d.file("b.json"), false, [](std::ostream& os) { os << "b"; });
  writeText(d.file("b.json"), "theirs");
  EXPECT_THROW(set.commit(), InputError);
  EXPECT_FALSE(fs::exists(d.file("a.json")));  // all or none
  EXPECT_EQ(slurp(d.file("b.json")), "theirs");
  EXPECT_TRUE(hiddenFiles(d.path()).empty());
}

TEST(Output, ALongNameFitsNameMaxWithItsTemporary) {
  TempDir d;
  for (std::size_t n : {240u, 250u, 255u}) {
    const std::string name = std::string(n - 4, 'x') + ".pcd";
    writeText(d.file(name), "ok");
    EXPECT_EQ(slurp(d.file(name)), "ok") << n;
  }
  // A name cut inside a UTF-8 sequence would still be a valid file name; the temporary keeps whole
  // characters.
  const std::string wide = [] {
    std::string s;
    for (int i = 0; i < 83; ++i) s += "\xE2\x82\xAC";  // 249 bytes
    return s + ".pcd";
  }();
  writeText(d.file(wide), "euro");
  EXPECT_EQ(slurp(d.file(wide)), "euro");
  EXPECT_TRUE(hiddenFiles(d.path()).empty());
}

TEST(Output, AReplacedFileKeepsItsPermissions) {
  TempDir d;
  const std::string f = d.file("private.fgm.json");
  writeText(f, "old");
  ASSERT_EQ(::chmod(f.c_str(), 0600), 0);
  writeText(f, "new");
  struct stat st {};
  ASSERT_EQ(::stat(f.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0600u);
  EXPECT_EQ(slurp(f), "new");
}

TEST(Output, OnlyRegularFilesAreWrittenEvenWithForce) {
  TempDir d;
  const std::string fifo = d.file("out.pcd");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  EXPECT_THROW(writeFileAtomically(fifo, true, [](std::ostream& os) { os << "x"; }), InputError);
  EXPECT_TRUE(fs::is_fifo(fifo));
  EXPECT_THROW(writeFileAtomically("/dev/null", true, [](std::ostream& os) { os << "x"; }), InputError);
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
  EXPECT_THROW(writeFileAtomically(d.path().string(), true, [](std::ostream& os) { os << "x"; }), InputError);
}

TEST(Output, SymbolicLinks) {
  TempDir d;
  const std::string dangling = d.file("dangling.pcd");
  fs::create_symlink(d.file("nowhere.pcd"), dangling);
  EXPECT_THROW(writeFileAtomically(dangling, false, [](std::ostream& os) { os << "x"; }), InputError);
  EXPECT_THROW(writeFileAtomically(dangling, true, [](std::ostream& os) { os << "x"; }), InputError);
  EXPECT_TRUE(fs::is_symlink(dangling));
  EXPECT_FALSE(fs::exists(d.file("nowhere.pcd")));
  // With --force, a link to a file: the file it names is replaced, the link stays.
  writeText(d.file("real.json"), "old");
  fs::create_symlink("real.json", d.file("link.json"));
  EXPECT_THROW(writeFileAtomically(d.file("link.json"), false, [](std::ostream& os) { os << "x"; }), InputError);
  writeFileAtomically(d.file("link.json"), true, [](std::ostream& os) { os << "new"; });
  EXPECT_TRUE(fs::is_symlink(d.file("link.json")));
  EXPECT_EQ(slurp(d.file("real.json")), "new");
}

TEST(Output, AnInputIsNeverAnOutput) {
  TempDir d;
  const std::string view = d.file("view_00.pcd");
  writeText(view, "a view");
  protectInput(view);
  try {
    writeFileAtomically(view, true, [](std::ostream& os) { os << "a model's cloud"; });
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is an input"), std::string::npos) << e.what();
  }
  // The same file by another name.
  fs::create_hard_link(view, d.file("same.pcd"));
  EXPECT_THROW(writeFileAtomically(d.file("same.pcd"), true, [](std::ostream& os) { os << "x"; }), InputError);
  EXPECT_EQ(slurp(view), "a view");
}

TEST(Output, AFailedCommandRemovesOnlyTheEmptyFoldersItMade) {
  TempDir d;
  const std::string out = d.file("new/deeper");
  {
    OutputFolder folder(out);
    EXPECT_TRUE(fs::is_directory(out));
  }
  EXPECT_FALSE(fs::exists(d.file("new")));  // both levels it made
  {
    OutputFolder folder(out);
    writeText(out + "/theirs.txt", "another program's file");  // written there meanwhile
  }
  EXPECT_EQ(slurp(out + "/theirs.txt"), "another program's file");
  {
    OutputFolder folder(d.file("kept"));
    folder.keep();
  }
  EXPECT_TRUE(fs::is_directory(d.file("kept")));
}

// removeUnfinishedOutputs keeps its lock until the process exits, so each case runs in a child
// process (a death test) and the parent looks at what it left.
TEST(Output, AnInterruptedRunLeavesNothing) {
  TempDir d;
  const std::string out = d.file("scenes");
  EXPECT_EXIT(
      {
        OutputFolder folder(out);
        OutputSet set;
        set.add(out + "/scene_000.pcd", false, [](std::ostream& os) { os << std::string(1 << 16, 'x'); });
        if (fs::is_empty(out)) std::_Exit(1);
        removeUnfinishedOutputs();  // what the signal thread does before exiting with 130
        std::_Exit(0);
      },
      ::testing::ExitedWithCode(0), "");
  EXPECT_FALSE(fs::exists(out));
}

TEST(Output, ASignalAfterTheCommitKeepsWhatWasPutInPlace) {
  TempDir d;
  const std::string out = d.file("parts");
  EXPECT_EXIT(
      {
        OutputFolder folder(out);
        OutputSet set;
        set.add(out + "/component_00.pcd", false, [](std::ostream& os) { os << "done"; });
        set.commit();
        // The signal arrives before folder.keep(): the folder holds outputs and stays.
        std::_Exit(removeUnfinishedOutputs() ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
  EXPECT_EQ(slurp(out + "/component_00.pcd"), "done");
  EXPECT_EQ(std::distance(fs::directory_iterator(out), fs::directory_iterator()), 1);
}

TEST(Params, EveryDocumentedBoundIsInRange) {
  std::vector<std::vector<ParamSpec>> tables = {
      LevelParams::describe(),      SegmentParams::describe(),    RegistrationParams::describe(),
      ExtractionParams::describe(), GraphParams::describe(),      DetectionParams::describe(),
      AuthorParams::describe(),     EvaluationParams::describe(), sim::SensorParams::describe(),
      sim::ViewsParams::describe(), sim::ScenesParams::describe()};
  for (const auto& specs : tables)
    for (const ParamSpec& s : specs) {
      // The bounds as the help prints them (6 significant digits), as a user would type them.
      for (double bound : {s.min_value, s.max_value}) {
        std::ostringstream typed;
        typed << bound;
        EXPECT_TRUE(s.inRange(std::stod(typed.str()))) << s.name << " " << typed.str();
      }
      EXPECT_FALSE(s.inRange(std::numeric_limits<double>::quiet_NaN())) << s.name;
    }
  ExtractionParams p;
  for (const ParamSpec& s : ExtractionParams::describe()) {
    ExtractionParams q = p;
    s.set(&q, s.max_value);
    EXPECT_NO_THROW(validateParams(ExtractionParams::describe(), &q)) << s.name;
  }
}

TEST(Ply, AsciiListPropertiesBeforeTheCoordinatesAreSkippedByTheirCount) {
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty list uchar int ids\n"
      "property float y\nproperty float z\nend_header\n"
      "1 2 7 8 2 3\n4 0 5 6\n7 3 1 2 3 8 9\n";
  const Cloud c = parsePly(ply, "list.ply");
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c.points[0], Eigen::Vector3f(1, 2, 3));
  EXPECT_EQ(c.points[1], Eigen::Vector3f(4, 5, 6));
  EXPECT_EQ(c.points[2], Eigen::Vector3f(7, 8, 9));
  EXPECT_THROW(parsePly("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty list uchar int ids\n"
                        "property float y\nproperty float z\nend_header\n1 9 7 8 2 3\n4 0 5 6\n7 0 8 9\n",
                        "short.ply"),
               InputError);
}

TEST(Pcd, ACompressedSizeFieldCannotAnnounceGigabytes) {
  std::string bytes =
      "VERSION 0.7\nFIELDS x y z pad\nSIZE 4 4 4 8\nTYPE F F F F\nCOUNT 1 1 1 4096\nWIDTH 131000\nHEIGHT 1\n"
      "POINTS 131000\nDATA binary_compressed\n";
  const std::uint32_t sizes[2] = {4u, 131000u * 32780u};
  bytes.append(reinterpret_cast<const char*>(sizes), 8);
  bytes.append("\x00\x00\xe0\xff", 4);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_THROW(parsePcd(bytes, "bomb.pcd"), InputError);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.5);
  LoadOptions lo;
  lo.max_points = std::numeric_limits<std::size_t>::max();  // no wrap-around in the derived size limits
  EXPECT_THROW(parsePcd(bytes, "bomb.pcd", lo), InputError);
}

TEST(Model, NestingNodesAndNamesAreBoundedBeforeAnythingRecursive) {
  const std::string good = slurp(std::string(FG_SOURCE_DIR) + "/models/chair.fgm.json");
  ASSERT_NO_THROW(parseModel(good, "chair"));
  auto with = [&](const std::string& key, const std::string& value) {
    std::string t = good;
    const std::size_t at = t.find("\"" + key + "\": ");
    return t.insert(at, "\"" + key + "\": " + value + ", \"was_" + key + "\": 0, ");
  };
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  EXPECT_THROW(parseModel(with("parameters", deep), "deep"), InputError);
  // Brackets inside strings are text, not nesting.
  EXPECT_NO_THROW(parseModel(with("cloud", "\"" + std::string(200, '[') + "\""), "brackets").name);
  std::string nested64 = std::string(63, '[') + std::string(63, ']');
  EXPECT_NO_THROW(parseModel(with("parameters", nested64), "63 inside the document"));
  std::string named = good;
  named.replace(named.find("\"name\": \"chair\""), 15, "\"name\": \"../victim\"");
  EXPECT_THROW(parseModel(named, "victim"), InputError);
}

TEST(Assignment, RectangularIsOptimalAndCheapForManyRowsOrColumns) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  // Against every assignment of up to 3 columns to 5 rows, both ways round.
  for (int trial = 0; trial < 50; ++trial)
    for (auto [rows, cols] : {std::pair<int, int>{5, 3}, {3, 5}, {4, 4}}) {
      std::vector<float> g(std::size_t(rows * cols));
      for (float& x : g) x = u(rng) < 0.3f ? 0.0f : u(rng);
      const std::vector<int> a = assignMaxGain(g, rows, cols);
      double total = 0;
      std::vector<int> used(std::size_t(cols), 0);
      for (int r = 0; r < rows; ++r)
        if (a[std::size_t(r)] >= 0) {
          EXPECT_EQ(used[std::size_t(a[std::size_t(r)])]++, 0);
          total += double(g[std::size_t(r * cols + a[std::size_t(r)])]);
        }
      double best = 0;
      std::vector<int> perm(std::size_t(std::max(rows, cols)));
      std::iota(perm.begin(), perm.end(), 0);
      do {
        double t = 0;
        for (int r = 0; r < rows; ++r)
          if (perm[std::size_t(r)] < cols) t += double(g[std::size_t(r * cols + perm[std::size_t(r)])]);
        best = std::max(best, t);
      } while (std::next_permutation(perm.begin(), perm.end()));
      EXPECT_NEAR(total, best, 1e-5);
    }
  // 5,000 model nodes of a type against 4 scene components: linear in the 5,000, not cubic.
  std::vector<float> g(5000u * 4u);
  for (float& x : g) x = u(rng);
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<int> a = assignMaxGain(g, 4, 5000);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.5);
  EXPECT_EQ(std::count(a.begin(), a.end(), -1), 0);
}

TEST(Level, ACloudMarkedLevelKeepsUpAsUpWhenItsFloorIsRefitted) {
  // What `level` writes (world frame, marked level, identity VIEWPOINT) refitted as register and author do
  // (mode force, the sensor's up as prior): the prior is +z, not the optical frame's -y.
  Cloud c = test::levelScene();
  c.known_level = true;
  LevelParams p;
  p.mode = LevelMode::Force;
  p.up = UpPrior::Sensor;
  const LevelResult r = estimateLevel(c, p, "lv.pcd");
  EXPECT_TRUE(r.floor_found);
  EXPECT_LT(r.tilt_deg, 0.5f);
  c.known_level = false;  // a sensor-frame cloud without a VIEWPOINT: -y is up, and no floor is there
  EXPECT_THROW(estimateLevel(c, p, "raw.pcd"), InputError);
}

}  // namespace
}  // namespace fg
