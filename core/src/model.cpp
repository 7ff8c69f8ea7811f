// The model file, version 1 (docs/MODEL_FORMAT.md). The reader checks everything and reports the
// first problem with its JSON path; the writer is atomic and never overwrites unless asked.
#include "furnigraph/model.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <set>

#include <nlohmann/json.hpp>

#include "furnigraph/error.h"
#include "furnigraph/io.h"
#include "furnigraph/text.h"
#include "io_detail.h"

namespace fg {
namespace {

using json = nlohmann::json;

/// Checked access to a JSON document; every failure names the path.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}
  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw InputError(source_, path + ": " + what);
  }
  const json& field(const json& obj, const std::string& path, const char* key) const {
    if (!obj.is_object()) fail(path, "expected an object");
    const auto it = obj.find(key);
    if (it == obj.end()) fail(join(path, key), "missing");
    return *it;
  }
  bool has(const json& obj, const char* key) const { return obj.is_object() && obj.contains(key); }
  static std::string join(const std::string& path, const char* key) { return path.empty() ? key : path + "." + key; }
  static std::string at(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

  /// Every number ends up in a float (detail::sensibleFloat).
  double number(const json& v, const std::string& path) const {
    if (!v.is_number()) fail(path, "expected a number");
    const double d = v.get<double>();
    if (!detail::sensibleFloat(d)) fail(path, "expected a finite number (at most 1e30 in size)");
    return d;
  }
  double number(const json& obj, const std::string& path, const char* key) const {
    return number(field(obj, path, key), join(path, key));
  }
  double nonNegative(const json& obj, const std::string& path, const char* key) const {
    const double d = number(obj, path, key);
    if (d < 0) fail(join(path, key), "must not be negative");
    return d;
  }
  int integer(const json& v, const std::string& path) const {
    if (!v.is_number_integer()) fail(path, "expected a whole number");
    if (v.is_number_unsigned() ? v.get<std::uint64_t>() > std::uint64_t(std::numeric_limits<int>::max())
                               : (v.get<std::int64_t>() < std::numeric_limits<int>::min() ||
                                  v.get<std::int64_t>() > std::numeric_limits<int>::max()))
      fail(path, "expected a whole number of at most 32 bits");
    return v.get<int>();
  }
  std::string string(const json& obj, const std::string& path, const char* key) const {
    const json& v = field(obj, path, key);
    if (!v.is_string()) fail(join(path, key), "expected a string");
    return v.get<std::string>();
  }
  bool boolean(const json& obj, const std::string& path, const char* key) const {
    const json& v = field(obj, path, key);
    if (!v.is_boolean()) fail(join(path, key), "expected true or false");
    return v.get<bool>();
  }
  const json& array(const json& obj, const std::string& path, const char* key) const {
    const json& v = field(obj, path, key);
    if (!v.is_array()) fail(join(path, key), "expected an array");
    return v;
  }
  template <int N>
  Eigen::Matrix<float, N, 1> vec(const json& obj, const std::string& path, const char* key) const {
    const json& v = field(obj, path, key);
    const std::string p = join(path, key);
    if (!v.is_array() || v.size() != std::size_t(N)) fail(p, "expected an array of " + std::to_string(N) + " numbers");
    Eigen::Matrix<float, N, 1> out;
    for (int i = 0; i < N; ++i) out[i] = float(number(v[std::size_t(i)], at(p, std::size_t(i))));
    return out;
  }

 private:
  std::string source_;
};

json vec(const Eigen::Vector3f& v) {
  return {v.x(), v.y(), v.z()};
}

json features(const Features& f) {
  return {{"height", f.height}, {"height_std", f.height_std}, {"area", f.area}};
}

/// Where `text` first nests arrays and objects deeper than kMaxModelNesting (a byte offset), or npos.
/// A plain scan, before any parser or writer could recurse on it.
std::size_t tooDeepAt(const std::string& text) {
  int depth = 0;
  bool in_string = false, escaped = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxModelNesting) return i;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return std::string::npos;
}

/// One node of a model file (`p` its path in the file, for errors).
Node parseNode(const Reader& r, const json& jn, const std::string& p) {
  Node n;
  n.id = r.integer(r.field(jn, p, "id"), p + ".id");
  const std::string type = r.string(jn, p, "type");
  if (!parseComponentType(type, n.type))
    r.fail(p + ".type", "expected horizontal, vertical or leg, found \"" + type + "\"");
  n.label = r.string(jn, p, "label");
  n.main = r.boolean(jn, p, "main");
  const json& f = r.field(jn, p, "features");
  const std::string pf = p + ".features";
  n.features = {float(r.number(f, pf, "height")), float(r.nonNegative(f, pf, "height_std")),
                float(r.nonNegative(f, pf, "area"))};
  const json& u = r.field(jn, p, "uncertainty");
  const std::string pu = p + ".uncertainty";
  n.uncertainty = {float(r.nonNegative(u, pu, "height")), float(r.nonNegative(u, pu, "height_std")),
                   float(r.nonNegative(u, pu, "area"))};
  n.center = r.vec<3>(jn, p, "center");
  n.normal = r.vec<3>(jn, p, "normal");
  const json& pca = r.field(jn, p, "pca");
  n.eigenvalues = r.vec<3>(pca, p + ".pca", "eigenvalues");
  const json& ev = r.array(pca, p + ".pca", "eigenvectors");
  if (ev.size() != 3) r.fail(p + ".pca.eigenvectors", "expected 3 vectors");
  for (std::size_t c = 0; c < 3; ++c) {
    const std::string pe = Reader::at(p + ".pca.eigenvectors", c);
    if (!ev[c].is_array() || ev[c].size() != 3) r.fail(pe, "expected an array of 3 numbers");
    for (std::size_t i = 0; i < 3; ++i) n.eigenvectors(int(i), int(c)) = float(r.number(ev[c][i], Reader::at(pe, i)));
  }
  const json& box = r.field(jn, p, "box");
  n.box.center = r.vec<3>(box, p + ".box", "center");
  n.box.size = r.vec<3>(box, p + ".box", "size");
  n.box.yaw = float(r.number(box, p + ".box", "yaw"));
  if (r.has(jn, "points")) {
    const double pts = r.nonNegative(jn, p, "points");
    if (pts > 1e12 || pts != std::floor(pts)) r.fail(p + ".points", "expected a whole number of points");
    n.points = std::size_t(pts);
  }
  return n;
}

/// One subgraph: its quadrants, its nodes (ids of `ids`) and their weights.
Subgraph parseSubgraph(const Reader& r, const json& js, const std::string& p, const std::set<int>& ids) {
  Subgraph s;
  const json& q = r.array(js, p, "quadrants");
  for (std::size_t i = 0; i < q.size(); ++i) {
    const std::string name = q[i].is_string() ? q[i].get<std::string>() : "";
    bool ok = false;
    for (Quadrant x : {Quadrant::FrontLeft, Quadrant::FrontRight, Quadrant::BackLeft, Quadrant::BackRight})
      if (name == quadrantName(x)) s.quadrants.push_back(x), ok = true;
    if (!ok) r.fail(Reader::at(p + ".quadrants", i), "expected front_left, front_right, back_left or back_right");
  }
  const json& sn = r.array(js, p, "nodes");
  for (std::size_t i = 0; i < sn.size(); ++i) {
    const int id = r.integer(sn[i], Reader::at(p + ".nodes", i));
    if (!ids.count(id)) r.fail(Reader::at(p + ".nodes", i), "no node with id " + std::to_string(id));
    s.nodes.push_back(id);
  }
  const json& sw = r.array(js, p, "weights");
  if (sw.size() != s.nodes.size())
    r.fail(p + ".weights", "expected one weight per node (" + std::to_string(s.nodes.size()) + ")");
  for (std::size_t i = 0; i < sw.size(); ++i) {
    const double w = r.number(sw[i], Reader::at(p + ".weights", i));
    if (w < 0) r.fail(Reader::at(p + ".weights", i), "must not be negative");
    s.weights.push_back(float(w));
  }
  return s;
}

/// One view the model was made from: its file, its transform, its registration report.
ModelSource parseSource(const Reader& r, const json& js, const std::string& p) {
  ModelSource s;
  s.file = r.string(js, p, "file");
  const json& t = r.array(js, p, "transform");
  if (t.size() != 4) r.fail(p + ".transform", "expected 4 rows");
  for (std::size_t row = 0; row < 4; ++row) {
    if (!t[row].is_array() || t[row].size() != 4) r.fail(Reader::at(p + ".transform", row), "expected 4 numbers");
    for (std::size_t c = 0; c < 4; ++c)
      s.transform.matrix()(int(row), int(c)) =
          float(r.number(t[row][c], Reader::at(Reader::at(p + ".transform", row), c)));
  }
  if (r.has(js, "registration") && !js["registration"].is_null()) s.registration = js["registration"].dump();
  return s;
}

}  // namespace

std::string modelToJson(const FurnitureModelFile& m) {
  const FurnitureGraph& g = m.graph;
  json j;
  j["format"] = kModelFormat;
  j["version"] = kModelVersion;
  j["name"] = m.name;
  j["class"] = m.cls;
  j["cloud"] = m.cloud;
  j["front"] = {g.front.x(), g.front.y()};
  json nodes = json::array();
  for (std::size_t k = 0; k < g.nodes.size(); ++k) {
    const Node& n = g.nodes[k];
    json ev = json::array();
    for (int c = 0; c < 3; ++c) ev.push_back(vec(n.eigenvectors.col(c)));
    nodes.push_back({{"id", n.id},
                     {"type", componentTypeName(n.type)},
                     {"label", n.label},
                     {"main", n.main},
                     {"features", features(n.features)},
                     {"uncertainty", features(n.uncertainty)},
                     {"weight", k < g.weights.size() ? g.weights[k] : 0.0f},
                     {"center", vec(n.center)},
                     {"normal", vec(n.normal)},
                     {"pca", {{"eigenvalues", vec(n.eigenvalues)}, {"eigenvectors", ev}}},
                     {"box", {{"center", vec(n.box.center)}, {"size", vec(n.box.size)}, {"yaw", n.box.yaw}}},
                     {"points", n.points}});
  }
  j["nodes"] = nodes;
  j["edges"] = json::array();
  for (const Edge& e : g.edges) j["edges"].push_back({e.a, e.b});
  j["opposite"] = json::array();
  for (const auto& [a, b] : g.opposite) j["opposite"].push_back({a, b});
  j["subgraphs"] = json::array();
  for (const Subgraph& s : g.subgraphs) {
    json q = json::array();
    for (Quadrant x : s.quadrants) q.push_back(quadrantName(x));
    j["subgraphs"].push_back({{"name", s.name()}, {"quadrants", q}, {"nodes", s.nodes}, {"weights", s.weights}});
  }
  j["feature_weights"] = json::object();
  for (ComponentType t : {ComponentType::Horizontal, ComponentType::Vertical, ComponentType::Leg}) {
    const FeatureWeights& w = g.feature_weights[std::size_t(t)];
    j["feature_weights"][componentTypeName(t)] = {{"height", w.height}, {"height_std", w.height_std}, {"area", w.area}};
  }
  j["parameters"] = json::parse(m.parameters.empty() ? "{}" : m.parameters);
  json sources = json::array();
  for (const ModelSource& s : m.sources) {
    json t = json::array();
    for (int r = 0; r < 4; ++r)
      t.push_back({s.transform.matrix()(r, 0), s.transform.matrix()(r, 1), s.transform.matrix()(r, 2),
                   s.transform.matrix()(r, 3)});
    sources.push_back({{"file", s.file},
                       {"transform", t},
                       {"registration", s.registration.empty() ? json(nullptr) : json::parse(s.registration)}});
  }
  j["provenance"] = {{"tool", m.tool}, {"date", m.date}, {"sources", sources}};
  return j.dump(2) + "\n";
}

FurnitureModelFile parseModel(const std::string& text, const std::string& source) {
  const Reader r(source);
  if (const std::size_t at = tooDeepAt(text); at != std::string::npos)
    throw InputError(source, "arrays and objects nested more than " + std::to_string(kMaxModelNesting) +
                                 " deep (at byte " + std::to_string(at) +
                                 "); FurniGraph models nest fewer than 10 deep");
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers like 1e999
    throw InputError(source, std::string("not JSON: ") + e.what());
  }
  if (!j.is_object()) r.fail("(document)", "expected an object");
  const std::string fmt = r.string(j, "", "format");
  if (fmt != kModelFormat) r.fail("format", "expected \"" + std::string(kModelFormat) + "\", found \"" + fmt + "\"");
  const int version = r.integer(r.field(j, "", "version"), "version");
  if (version > kModelVersion)
    throw InputError(source, "model format version " + std::to_string(version) +
                                 " is newer than this FurniGraph reads (" + std::to_string(kModelVersion) +
                                 "); update FurniGraph");
  if (version < 1) r.fail("version", "must be at least 1");
  FurnitureModelFile m;
  m.name = r.string(j, "", "name");
  // The name makes the file names NAME.fgm.json and NAME.pcd beside it: a plain file name only.
  if (const std::string why = plainNameProblem(m.name); !why.empty()) r.fail("name", why);
  m.cls = r.string(j, "", "class");
  m.cloud = r.has(j, "cloud") ? r.string(j, "", "cloud") : std::string();
  if (const std::string why = m.cloud.empty() ? "" : plainNameProblem(m.cloud); !why.empty()) r.fail("cloud", why);
  FurnitureGraph& g = m.graph;
  g.front = r.vec<2>(j, "", "front");
  if (g.front.norm() < 1e-6f) r.fail("front", "must not be zero");
  // A unit vector as written is kept bit for bit: normalising it again can move its last bit, and
  // a model must read back as it was written (found by fuzz_model).
  if (std::abs(g.front.squaredNorm() - 1.0f) > 4 * std::numeric_limits<float>::epsilon()) g.front.normalize();
  const json& nodes = r.array(j, "", "nodes");
  if (nodes.empty()) r.fail("nodes", "must not be empty");
  if (nodes.size() > kMaxModelNodes)
    r.fail("nodes", std::to_string(nodes.size()) + " nodes, more than the " + std::to_string(kMaxModelNodes) +
                        " a model may have");
  std::set<int> ids;
  int mains = 0;
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    const std::string p = Reader::at("nodes", k);
    const json& jn = nodes[k];
    Node n = parseNode(r, jn, p);
    if (!ids.insert(n.id).second) r.fail(p + ".id", "duplicate id " + std::to_string(n.id));
    mains += n.main;
    g.nodes.push_back(n);
  }
  if (mains != 1) r.fail("nodes", "exactly one node must be the main node (found " + std::to_string(mains) + ")");
  for (const Node& n : g.nodes)
    if (n.main && n.type != ComponentType::Horizontal)
      r.fail("nodes", "the main node (id " + std::to_string(n.id) + ") must be a horizontal plane");
  auto pairOf = [&](const json& v, const std::string& p) {
    if (!v.is_array() || v.size() != 2) r.fail(p, "expected a pair of node ids");
    const int a = r.integer(v[0], p + "[0]"), b = r.integer(v[1], p + "[1]");
    if (!ids.count(a)) r.fail(p + "[0]", "no node with id " + std::to_string(a));
    if (!ids.count(b)) r.fail(p + "[1]", "no node with id " + std::to_string(b));
    if (a == b) r.fail(p, "joins node " + std::to_string(a) + " to itself");
    return std::make_pair(std::min(a, b), std::max(a, b));
  };
  const json& edges = r.array(j, "", "edges");
  const std::size_t pairs = ids.size() * (ids.size() - 1) / 2;
  if (edges.size() > pairs) r.fail("edges", "more edges than there are pairs of nodes");
  for (std::size_t k = 0; k < edges.size(); ++k) {
    const auto [a, b] = pairOf(edges[k], Reader::at("edges", k));
    g.edges.push_back({a, b});
  }
  const json& opp = r.array(j, "", "opposite");
  if (opp.size() > pairs) r.fail("opposite", "more pairs than there are pairs of nodes");
  for (std::size_t k = 0; k < opp.size(); ++k) g.opposite.push_back(pairOf(opp[k], Reader::at("opposite", k)));
  const json& subs = r.array(j, "", "subgraphs");
  if (subs.empty()) r.fail("subgraphs", "must not be empty");
  if (subs.size() > kMaxModelSubgraphs)
    r.fail("subgraphs", std::to_string(subs.size()) + " subgraphs, more than the " +
                            std::to_string(kMaxModelSubgraphs) + " a model may have");
  for (std::size_t k = 0; k < subs.size(); ++k) {
    const std::string p = Reader::at("subgraphs", k);
    g.subgraphs.push_back(parseSubgraph(r, subs[k], p, ids));
  }
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    const std::string p = Reader::at("nodes", k);
    const double w = r.has(nodes[k], "weight") ? r.nonNegative(nodes[k], p, "weight") : 0.0;
    g.weights.push_back(float(w));
  }
  const json& fw = r.field(j, "", "feature_weights");
  for (ComponentType t : {ComponentType::Horizontal, ComponentType::Vertical, ComponentType::Leg}) {
    const std::string p = std::string("feature_weights.") + componentTypeName(t);
    const json& w = r.field(fw, "feature_weights", componentTypeName(t));
    g.feature_weights[std::size_t(t)] = {float(r.nonNegative(w, p, "height")), float(r.nonNegative(w, p, "height_std")),
                                         float(r.nonNegative(w, p, "area"))};
  }
  if (r.has(j, "parameters")) {
    if (!j["parameters"].is_object()) r.fail("parameters", "expected an object");
    m.parameters = j["parameters"].dump();
  }
  const json& prov = r.field(j, "", "provenance");
  m.tool = r.string(prov, "provenance", "tool");
  m.date = r.string(prov, "provenance", "date");
  const json& srcs = r.array(prov, "provenance", "sources");
  for (std::size_t k = 0; k < srcs.size(); ++k) {
    const std::string p = Reader::at("provenance.sources", k);
    m.sources.push_back(parseSource(r, srcs[k], p));
  }
  return m;
}

FurnitureModelFile readModel(const std::string& path) {
  LoadOptions lo;
  lo.max_points = 1'000'000;  // bounds the file size a model may have (256 MB)
  return parseModel(detail::readWholeFile(path, lo), path);
}

void writeModel(const FurnitureModelFile& model, const std::string& path, bool overwrite, OutputSet* set) {
  const std::string text = modelToJson(model);
  (void)parseModel(text, path);  // never write what the reader would refuse
  auto write = [&](std::ostream& os) { os << text; };
  if (set)
    set->add(path, overwrite, write);
  else
    writeFileAtomically(path, overwrite, write);
}

}  // namespace fg
