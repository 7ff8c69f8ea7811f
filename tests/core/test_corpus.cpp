// The furniture corpus: the committed table, its split rule, the reserved entries and their
// refusal, and the catalogs of sweethome3d-furniture read in place.
#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "furnigraph/error.h"
#include "furnigraph/sim/corpus.h"
#include "test_util.h"

namespace fg::sim {
namespace {

std::string corpusDir() {
  return std::string(FG_SOURCE_DIR) + "/resources/corpus";
}
std::vector<CorpusPiece> table() {
  return readCorpusTable(corpusDir() + "/pieces.tsv");
}

TEST(Corpus, TheCompiledReservedListIsTheCommittedOne) {
  std::ifstream in(corpusDir() + "/reserved.tsv");
  ASSERT_TRUE(in);
  std::set<std::tuple<std::string, int, std::string>> file, compiled;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("catalog\t", 0) == 0) continue;
    const auto t1 = line.find('\t'), t2 = line.find('\t', t1 + 1);
    file.emplace(line.substr(0, t1), std::stoi(line.substr(t1 + 1, t2 - t1 - 1)), line.substr(t2 + 1));
  }
  for (const ReservedEntry& r : reservedEntries()) compiled.emplace(r.catalog, r.index, r.name);
  EXPECT_EQ(file.size(), 22u);
  EXPECT_EQ(file, compiled);
}

TEST(Corpus, AReservedEntryIsRefusedBeforeAnythingIsOpened) {
  for (const ReservedEntry& r : reservedEntries()) {
    EXPECT_TRUE(isReserved(r.catalog, r.index));
    CorpusPiece p;
    p.catalog = r.catalog;
    p.index = r.index;
    p.name = r.name;
    p.cls = "chair";
    // A catalog folder that does not exist: the refusal comes first, naming the entry.
    try {
      loadCorpusFurniture("/nonexistent/catalogs", p);
      ADD_FAILURE() << p.id() << " was not refused";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("reserved"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(p.id()), std::string::npos) << e.what();
    }
  }
  EXPECT_FALSE(isReserved("BlendSwap-CC-0", 94));
  EXPECT_FALSE(isReserved("Scopia", 93));
}

TEST(Corpus, ATableListingAReservedEntryIsRefused) {
  const test::TempDir dir;
  const std::string path = dir.file("pieces.tsv");
  {
    std::ofstream out(path);
    out << "catalog\tindex\tname\tclass\tsplit\twidth_cm\tdepth_cm\theight_cm\tcategory\n"
        << "Scopia\t33\tCoffee table\tcenter_table\ttune\t143.9\t64.1\t51.1\tLiving room\n"
        << "Scopia\t34\tCoffee table\tcenter_table\ttune\t100\t60\t45\tLiving room\n";
  }
  try {
    readCorpusTable(path);
    ADD_FAILURE() << "the reserved row was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("reserved"), std::string::npos) << e.what();
  }
}

TEST(Corpus, TheTableFollowsTheSplitRuleWithEveryClassInBothSplits) {
  const std::vector<CorpusPiece> pieces = table();
  ASSERT_GT(pieces.size(), 150u);
  const auto rule = splitByRule(pieces);
  std::map<std::string, std::map<std::string, int>> count;
  for (const CorpusPiece& p : pieces) {
    EXPECT_FALSE(isReserved(p.catalog, p.index)) << p.id();
    EXPECT_EQ(rule.at(p.id()), p.split) << p.id();
    ++count[p.cls][p.split];
  }
  int tune = 0, all = 0;
  for (const std::string& cls : classNames()) {
    EXPECT_GE(count[cls]["tune"], 1) << cls;
    EXPECT_GE(count[cls]["validation"], 1) << cls;
  }
  for (auto& [cls, c] : count) tune += c["tune"], all += c["tune"] + c["validation"];
  EXPECT_NEAR(double(tune) / all, 0.6, 0.05);
  // The rule is the FNV-1a hash of the id: fixed values pin it.
  EXPECT_EQ(fnv1a(""), 0x811c9dc5u);
  EXPECT_EQ(fnv1a("a"), 0xe40c292cu);
}

TEST(Corpus, EveryTableEntryIsInTheInstalledCatalogsAsTheTableSays) {
  ASSERT_TRUE(std::filesystem::is_directory(kDefaultCatalogDir))
      << "the corpus needs the Debian package sweethome3d-furniture (scripts/packages.txt)";
  std::map<std::string, std::map<int, CatalogRecord>> catalogs;
  for (const CorpusPiece& p : table()) {
    if (!catalogs.count(p.catalog)) catalogs[p.catalog] = readCatalogArchive(kDefaultCatalogDir, p.catalog);
    const auto& records = catalogs[p.catalog];
    const auto it = records.find(p.index);
    ASSERT_NE(it, records.end()) << p.id();
    EXPECT_EQ(it->second.name, p.name) << p.id();
    EXPECT_LT((it->second.size_cm - p.size_cm).cwiseAbs().maxCoeff(), 0.05f) << p.id();
    EXPECT_FALSE(it->second.door_or_window) << p.id();
    EXPECT_EQ(it->second.elevation_cm, 0.0f) << p.id() << ": a piece of the corpus stands on the floor";
  }
  EXPECT_EQ(catalogs.size(), 4u);  // Reallusion's entries are people
  // The catalog reader never hands out a reserved entry.
  for (const ReservedEntry& r : reservedEntries())
    EXPECT_EQ(readCatalogArchive(kDefaultCatalogDir, r.catalog).count(r.index), 0u) << r.catalog << "#" << r.index;
}

TEST(Corpus, APieceComesAtItsCatalogSizeInTheSimulatorsFrame) {
  int loaded = 0;
  for (const CorpusPiece& p : table()) {
    if (p.id() != "Scopia#33" && p.id() != "BlendSwap-CC-0#26") continue;  // a coffee table, an oak chair
    ++loaded;
    const FurnitureModel m = loadCorpusFurniture(kDefaultCatalogDir, p);
    const Eigen::AlignedBox3f b = m.mesh.bounds();
    EXPECT_LT((b.sizes() - p.size_cm / 100.0f).cwiseAbs().maxCoeff(), 0.002f) << p.id();
    EXPECT_NEAR(b.min().z(), 0.0f, 1e-4f);
    EXPECT_LT(b.center().head<2>().norm(), 0.002f);
    EXPECT_EQ(m.split, p.split);
    EXPECT_EQ(m.cls, p.cls);
    EXPECT_EQ(m.instance, p.id());
    EXPECT_GT(m.main_height, 0.3f);  // the top of the table, the chair's seat
    EXPECT_LT(m.main_height, 0.6f);
  }
  EXPECT_EQ(loaded, 2);
}

TEST(Corpus, AMissingCatalogNamesThePackage) {
  CorpusPiece p = table().front();
  try {
    loadCorpusFurniture("/nonexistent/catalogs", p);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sweethome3d-furniture"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fg::sim
