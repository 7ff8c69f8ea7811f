// The model file of an authoring run (docs/MODEL_FORMAT.md): shared by `furnigraph-cli author` and
// the workbench's Save model, so that both write the same file for the same run.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "furnigraph/author.h"
#include "furnigraph/error.h"
#include "furnigraph/io.h"
#include "furnigraph/version.h"

namespace fg {
namespace {

using json = nlohmann::json;

json paramsObject(const std::vector<ParamSpec>& specs, const void* params) {
  json j = json::object();
  for (const ParamSpec& s : specs) {
    const double v = s.get(params);
    if (s.kind == ParamSpec::Kind::Choice)
      j[s.name] = s.choices[std::size_t(v)];
    else if (s.kind == ParamSpec::Kind::Bool)
      j[s.name] = v != 0;
    else if (s.kind == ParamSpec::Kind::Integer)
      j[s.name] = std::llround(v);
    else
      j[s.name] = v;
  }
  return j;
}

/// Parameters that earlier models record and this version no longer has: read and ignored (what
/// their default chose is now always done; docs/MODEL_FORMAT.md "parameters").
bool retiredParam(const std::string& group, const std::string& name) {
  return group == "registration" && (name == "overlap-normals" || name == "full-dof");
}

void readParamsObject(const json& j, const std::vector<ParamSpec>& specs, void* params, const std::string& source,
                      const std::string& group) {
  if (!j.is_object()) throw InputError(source, group + ": expected an object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const ParamSpec* spec = nullptr;
    for (const ParamSpec& s : specs)
      if (s.name == it.key()) spec = &s;
    if (!spec && retiredParam(group, it.key())) continue;
    if (!spec) throw InputError(source, group + "." + it.key() + ": unknown parameter");
    double v = 0;
    if (spec->kind == ParamSpec::Kind::Choice) {
      if (!it->is_string()) throw InputError(source, group + "." + it.key() + ": expected a name");
      const auto& c = spec->choices;
      const auto pos = std::find(c.begin(), c.end(), it->get<std::string>());
      if (pos == c.end())
        throw InputError(source, group + "." + it.key() + ": unknown choice '" + it->get<std::string>() + "'");
      v = double(pos - c.begin());
    } else if (spec->kind == ParamSpec::Kind::Bool) {
      if (!it->is_boolean()) throw InputError(source, group + "." + it.key() + ": expected true or false");
      v = it->get<bool>() ? 1 : 0;
    } else {
      if (!it->is_number()) throw InputError(source, group + "." + it.key() + ": expected a number");
      v = it->get<double>();
      if (!spec->inRange(v))
        throw InputError(source, group + "." + it.key() + ": " + std::to_string(v) + " is outside [" +
                                     std::to_string(spec->min_value) + ", " + std::to_string(spec->max_value) + "]");
    }
    spec->set(params, v);
  }
}

json matrixJson(const Eigen::Isometry3f& m) {
  json rows = json::array();
  for (int r = 0; r < 4; ++r) {
    json row = json::array();
    for (int c = 0; c < 4; ++c) row.push_back(m.matrix()(r, c));
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

std::string paramsJsonText(const std::vector<ParamSpec>& specs, const void* params) {
  return paramsObject(specs, params).dump();
}

std::string authorParamsJson(const AuthorParams& p) {
  return json{{"level", paramsObject(LevelParams::describe(), &p.level)},
              {"segment", paramsObject(SegmentParams::describe(), &p.segment)},
              {"registration", paramsObject(RegistrationParams::describe(), &p.registration)},
              {"extraction", paramsObject(ExtractionParams::describe(), &p.extraction)},
              {"graph", paramsObject(GraphParams::describe(), &p.graph)},
              {"author", paramsObject(AuthorParams::describe(), &p)}}
      .dump();
}

void authorParamsFromJson(const std::string& text, AuthorParams& p, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw InputError(source, std::string("parameters are not JSON: ") + e.what());
  }
  if (!j.is_object()) throw InputError(source, "parameters: expected an object");
  AuthorParams out = p;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& g = it.key();
    if (g == "level")
      readParamsObject(*it, LevelParams::describe(), &out.level, source, g);
    else if (g == "segment")
      readParamsObject(*it, SegmentParams::describe(), &out.segment, source, g);
    else if (g == "registration")
      readParamsObject(*it, RegistrationParams::describe(), &out.registration, source, g);
    else if (g == "extraction")
      readParamsObject(*it, ExtractionParams::describe(), &out.extraction, source, g);
    else if (g == "graph")
      readParamsObject(*it, GraphParams::describe(), &out.graph, source, g);
    else if (g == "author")
      readParamsObject(*it, AuthorParams::describe(), &out, source, g);
    else
      throw InputError(source, "parameters." + g + ": unknown group");
  }
  p = out;
}

std::string viewRegistrationJson(const ViewRegistration& r) {
  return json{{"verdict", r.verdict == ViewVerdict::Accepted ? "accepted" : "rejected"},
              {"reason", r.reason},
              {"anchor", r.anchor},
              {"converged", r.converged},
              {"iterations", r.iterations},
              {"fitness", r.fitness},
              {"rmse", r.rmse},
              {"correction", matrixJson(r.correction)},
              {"correction_translation", r.correction_translation},
              {"correction_rotation_deg", r.correction_rotation_deg},
              {"points", r.points},
              {"object_points", r.object_points},
              {"edge_points", r.edge_points},
              {"time_ms", r.time_ms}}
      .dump();
}

std::string sourcePathFor(const std::string& file, const std::string& model_path) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::absolute(model_path).parent_path();
  return fs::absolute(file).lexically_normal().lexically_relative(dir.lexically_normal()).generic_string();
}

void rebaseSources(FurnitureModelFile& m, const std::string& from, const std::string& to) {
  namespace fs = std::filesystem;
  const fs::path from_dir = fs::absolute(from).parent_path();
  for (ModelSource& s : m.sources)
    if (!s.file.empty() && fs::path(s.file).is_relative()) s.file = sourcePathFor((from_dir / s.file).string(), to);
}

FurnitureModelFile makeModelFile(const AuthorResult& r, const FurnitureGraph& graph, const AuthorParams& params,
                                 const std::string& name, const std::string& cls,
                                 const std::vector<std::string>& view_files) {
  FurnitureModelFile m;
  m.name = name;
  m.cls = cls;
  m.cloud = name + ".pcd";
  m.graph = graph;
  m.parameters = authorParamsJson(params);
  m.tool = std::string("furnigraph ") + FURNIGRAPH_VERSION;
  m.date = isoNow();
  for (std::size_t k = 0; k < r.views.size(); ++k) {
    ModelSource src;
    src.file = k < view_files.size() ? view_files[k] : r.views[k].name;
    src.transform = r.views[k].final_pose;
    if (k < r.registration.views.size()) src.registration = viewRegistrationJson(r.registration.views[k]);
    m.sources.push_back(src);
  }
  return m;
}

void writeModelAndCloud(const FurnitureModelFile& m, const Cloud& cloud, const std::string& out, bool overwrite,
                        OutputSet* set) {
  OutputSet own;
  OutputSet& files = set ? *set : own;
  writeModel(m, out, overwrite, &files);
  if (!m.cloud.empty()) {
    SaveOptions so;
    so.overwrite = overwrite;
    so.pcd_encoding = PcdEncoding::BinaryCompressed;
    so.output_set = &files;
    savePcd(cloud, (std::filesystem::path(out).parent_path() / m.cloud).string(), so);
  }
  if (!set) own.commit();
}

std::string isoNow() {
  // SOURCE_DATE_EPOCH (reproducible builds) fixes the date: scripts/make-models uses it.
  std::time_t t = std::time(nullptr);
  if (const char* e = std::getenv("SOURCE_DATE_EPOCH")) {
    char* end = nullptr;
    const long long v = std::strtoll(e, &end, 10);
    if (end != e && *end == '\0' && v >= 0) t = std::time_t(v);
  }
  char buf[32];
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace fg
