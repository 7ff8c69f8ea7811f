// The furniture corpus (resources/corpus/README.md): Sweet Home 3D catalogs read in place
// through minizip, the committed class/split table, and the reserved entries.
#include "furnigraph/sim/corpus.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <unzip.h>

#include "furnigraph/error.h"

namespace fg::sim {
namespace {

/// Appends code point `cp` as UTF-8.
void appendUtf8(std::string& out, std::uint32_t cp) {
  if (cp < 0x80) {
    out += char(cp);
  } else if (cp < 0x800) {
    out += char(0xC0 | (cp >> 6));
    out += char(0x80 | (cp & 0x3F));
  } else {
    out += char(0xE0 | (cp >> 12));
    out += char(0x80 | ((cp >> 6) & 0x3F));
    out += char(0x80 | (cp & 0x3F));
  }
}

/// A Java properties value: ISO-8859-1 bytes and \uXXXX escapes, as UTF-8.
std::string javaValue(const std::string& raw) {
  std::string out;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(raw[i]);
    if (c == '\\' && i + 5 < raw.size() && raw[i + 1] == 'u') {
      try {
        appendUtf8(out, std::uint32_t(std::stoul(raw.substr(i + 2, 4), nullptr, 16)));
        i += 5;
        continue;
      } catch (const std::exception&) {
      }
    }
    if (c == '\\' && i + 1 < raw.size()) {
      const char n = raw[++i];
      out += n == 't' ? '\t' : n == 'n' ? '\n' : n;
      continue;
    }
    appendUtf8(out, c);
  }
  return out;
}

/// One file of a zip archive, whole. InputError naming the archive when it cannot be read.
class ZipArchive {
 public:
  explicit ZipArchive(const std::string& path) : path_(path), zip_(unzOpen64(path.c_str())) {
    if (!zip_) throw InputError(path, "cannot open the catalog archive (not a zip file?)");
  }
  ~ZipArchive() { unzClose(zip_); }
  ZipArchive(const ZipArchive&) = delete;
  ZipArchive& operator=(const ZipArchive&) = delete;

  std::string read(const std::string& member, std::uint64_t max_bytes = 512ull << 20) {
    if (unzLocateFile(zip_, member.c_str(), 1) != UNZ_OK) throw InputError(path_, "has no member '" + member + "'");
    unz_file_info64 info{};
    if (unzGetCurrentFileInfo64(zip_, &info, nullptr, 0, nullptr, 0, nullptr, 0) != UNZ_OK)
      throw InputError(path_, "cannot read the entry of '" + member + "'");
    if (info.uncompressed_size > max_bytes)
      throw InputError(path_, "'" + member + "' is larger than " + std::to_string(max_bytes >> 20) + " MiB");
    if (unzOpenCurrentFile(zip_) != UNZ_OK) throw InputError(path_, "cannot open '" + member + "'");
    std::string data(std::size_t(info.uncompressed_size), '\0');
    const int n = data.empty() ? 0 : unzReadCurrentFile(zip_, data.data(), unsigned(data.size()));
    const int closed = unzCloseCurrentFile(zip_);
    if (n != int(data.size()) || closed != UNZ_OK) throw InputError(path_, "'" + member + "' is corrupt");
    return data;
  }

 private:
  std::string path_;
  unzFile zip_;
};

std::string archivePath(const std::string& catalog_dir, const std::string& catalog) {
  const std::string path = (std::filesystem::path(catalog_dir) / (catalog + ".sh3f")).string();
  if (!std::filesystem::is_regular_file(path))
    throw InputError(path, "no such catalog (the corpus reads the Debian package sweethome3d-furniture)");
  return path;
}

float number(const std::string& text, const std::string& where) {
  try {
    std::size_t used = 0;
    const float v = std::stof(text, &used);
    if (used == text.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw InputError(where, "'" + text + "' is not a number");
}

std::vector<std::string> splitTabs(const std::string& line) {
  std::vector<std::string> f;
  std::size_t start = 0;
  for (;;) {
    const std::size_t tab = line.find('\t', start);
    f.push_back(line.substr(start, tab == std::string::npos ? std::string::npos : tab - start));
    if (tab == std::string::npos) return f;
    start = tab + 1;
  }
}

}  // namespace

const std::vector<ReservedEntry>& reservedEntries() {
  static const std::vector<ReservedEntry> kReserved = {
      {"BlendSwap-CC-BY", 58, "Table"},      {"BlendSwap-CC-0", 93, "Chair"},
      {"BlendSwap-CC-0", 95, "Couch"},       {"BlendSwap-CC-BY", 22, "Coffee table"},
      {"BlendSwap-CC-0", 2, "Bed"},          {"BlendSwap-CC-BY", 130, "Dresser with drawers"},
      {"BlendSwap-CC-0", 27, "Oak table"},   {"BlendSwap-CC-0", 134, "Table"},
      {"BlendSwap-CC-0", 171, "Chair"},      {"BlendSwap-CC-0", 143, "Chair"},
      {"BlendSwap-CC-0", 132, "Sofa"},       {"BlendSwap-CC-0", 21, "Corner sofa"},
      {"Scopia", 34, "Coffee table"},        {"Scopia", 177, "Coffee table"},
      {"BlendSwap-CC-BY", 31, "Child bed"},  {"BlendSwap-CC-BY", 77, "Bed"},
      {"BlendSwap-CC-BY", 75, "Chest"},      {"BlendSwap-CC-0", 144, "Drawers cabinet"},
      {"BlendSwap-CC-BY", 63, "Wardrobe"},   {"BlendSwap-CC-BY", 121, "Bookcase"},
      {"BlendSwap-CC-BY", 66, "Wheelchair"}, {"BlendSwap-CC-0", 159, "Piano bench"}};
  return kReserved;
}

bool isReserved(const std::string& catalog, int index) {
  for (const ReservedEntry& r : reservedEntries())
    if (catalog == r.catalog && index == r.index) return true;
  return false;
}

std::uint32_t fnv1a(const std::string& text) {
  std::uint32_t h = 0x811c9dc5u;
  for (unsigned char c : text) h = (h ^ c) * 0x01000193u;
  return h;
}

std::map<std::string, std::string> splitByRule(const std::vector<CorpusPiece>& pieces) {
  std::map<std::string, std::vector<const CorpusPiece*>> by_class;
  for (const CorpusPiece& p : pieces) by_class[p.cls].push_back(&p);
  std::map<std::string, std::string> out;
  for (auto& [cls, list] : by_class) {
    std::sort(list.begin(), list.end(), [](const CorpusPiece* a, const CorpusPiece* b) {
      const std::uint32_t ha = fnv1a(a->id()), hb = fnv1a(b->id());
      return ha != hb ? ha < hb : a->id() < b->id();
    });
    const long n = long(list.size());
    const long tune = n > 1 ? std::clamp(std::lround(0.6 * double(n)), 1L, n - 1) : n;
    for (long k = 0; k < n; ++k) out[list[std::size_t(k)]->id()] = k < tune ? "tune" : "validation";
  }
  return out;
}

std::vector<CorpusPiece> readCorpusTable(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "cannot read the corpus table");
  std::vector<CorpusPiece> out;
  std::set<std::string> ids;
  std::vector<std::string> classes = classNames();
  classes.push_back("distractor");
  std::string line;
  int row = 0;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty() || line[0] == '#' || line.rfind("catalog\t", 0) == 0) continue;
    const std::string where = path + ":" + std::to_string(row);
    const std::vector<std::string> f = splitTabs(line);
    if (f.size() < 8) throw InputError(where, "expected 8 or 9 tab-separated fields");
    CorpusPiece p;
    p.catalog = f[0];
    const float index = number(f[1], where);
    if (index < 0 || index != std::floor(index) || index > 1e6f)
      throw InputError(where, "index must be a whole number");
    p.index = int(index);
    p.name = f[2];
    p.cls = f[3];
    p.split = f[4];
    p.size_cm = Eigen::Vector3f(number(f[5], where), number(f[6], where), number(f[7], where));
    p.category = f.size() > 8 ? f[8] : "";
    if (isReserved(p.catalog, p.index)) throw InputError(where, p.id() + " is reserved for an independent evaluation");
    if (std::find(classes.begin(), classes.end(), p.cls) == classes.end())
      throw InputError(where, "class '" + p.cls + "' is not one of the six classes or 'distractor'");
    if (p.split != "tune" && p.split != "validation") throw InputError(where, "split must be 'tune' or 'validation'");
    if (!(p.size_cm.array() > 0.0f).all()) throw InputError(where, "sizes must be positive");
    if (!ids.insert(p.id()).second) throw InputError(where, p.id() + " is listed twice");
    out.push_back(std::move(p));
  }
  return out;
}

namespace {

/// The entries of an open catalog archive (see readCatalogArchive).
std::map<int, CatalogRecord> readRecords(ZipArchive& zip, const std::string& path, const std::string& catalog) {
  std::istringstream text(zip.read("PluginFurnitureCatalog.properties", 16u << 20));
  std::map<int, std::map<std::string, std::string>> raw;
  std::string line;
  while (std::getline(text, line)) {
    // key#N=value (or key#N : value), keys of entries only.
    const std::size_t hash = line.find('#'), eq = line.find_first_of("=:");
    if (line.empty() || line[0] == '#' || line[0] == '!' || hash == std::string::npos || eq == std::string::npos ||
        hash > eq)
      continue;
    const std::string key = line.substr(0, hash);
    std::string num = line.substr(hash + 1, eq - hash - 1);
    while (!num.empty() && num.back() == ' ') num.pop_back();
    if (key.empty() || num.empty() || !std::all_of(num.begin(), num.end(), ::isdigit) || num.size() > 6) continue;
    const int index = std::stoi(num);
    if (isReserved(catalog, index)) continue;  // never read
    std::string value = line.substr(eq + 1);
    while (!value.empty() && (value.front() == ' ' || value.front() == '\t')) value.erase(0, 1);
    while (!value.empty() && (value.back() == '\r' || value.back() == ' ')) value.pop_back();
    raw[index][key] = javaValue(value);
  }
  std::map<int, CatalogRecord> out;
  for (const auto& [index, kv] : raw) {
    auto get = [&](const char* k) {
      const auto it = kv.find(k);
      return it == kv.end() ? std::string() : it->second;
    };
    if (get("model").empty() || get("width").empty()) continue;
    const std::string where = path + ": entry " + std::to_string(index);
    CatalogRecord r;
    r.index = index;
    r.name = get("name");
    r.category = get("category");
    r.model = get("model");
    if (!r.model.empty() && r.model[0] == '/') r.model.erase(0, 1);
    r.size_cm = Eigen::Vector3f(number(get("width"), where), number(get("depth"), where), number(get("height"), where));
    if (!get("elevation").empty()) r.elevation_cm = number(get("elevation"), where);
    r.door_or_window = get("doorOrWindow") == "true";
    if (const std::string rot = get("modelRotation"); !rot.empty()) {
      std::istringstream rs(rot);
      std::string tok;
      for (int k = 0; k < 9; ++k) {
        if (!(rs >> tok)) throw InputError(where, "modelRotation needs 9 numbers");
        r.model_rotation(k / 3, k % 3) = number(tok, where);
      }
    }
    out.emplace(index, std::move(r));
  }
  return out;
}

}  // namespace

std::map<int, CatalogRecord> readCatalogArchive(const std::string& catalog_dir, const std::string& catalog) {
  const std::string path = archivePath(catalog_dir, catalog);
  ZipArchive zip(path);
  return readRecords(zip, path, catalog);
}

FurnitureModel loadCorpusFurniture(const std::string& catalog_dir, const CorpusPiece& piece) {
  if (isReserved(piece.catalog, piece.index))
    throw InputError(piece.id(), "is reserved for an independent evaluation and is never read");
  const std::string path = archivePath(catalog_dir, piece.catalog);
  ZipArchive zip(path);
  const std::map<int, CatalogRecord> records = readRecords(zip, path, piece.catalog);
  const auto it = records.find(piece.index);
  if (it == records.end()) throw InputError(path, "has no furniture entry " + std::to_string(piece.index));
  const CatalogRecord& r = it->second;
  if (r.name != piece.name || (r.size_cm - piece.size_cm).cwiseAbs().maxCoeff() > 0.05f)
    throw InputError(path, "entry " + std::to_string(piece.index) + " is '" + r.name + "', not the corpus table's '" +
                               piece.name + "' (another version of the catalog?)");
  const std::string obj = zip.read(r.model);
  TriangleMesh mesh = loadMeshFromMemory(obj, path + ":" + r.model, r.size_cm / 100.0f, r.model_rotation);
  FurnitureModel m =
      meshFurniture(std::move(mesh), piece.cls == "distractor" ? "distractor:" + piece.name : piece.cls, piece.id());
  m.split = piece.split;
  return m;
}

}  // namespace fg::sim
