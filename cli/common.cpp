#include "common.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <mutex>

#include <unistd.h>

#include "furnigraph/error.h"
#include "furnigraph/level.h"
#include "furnigraph/model.h"
#include "furnigraph/text.h"

namespace fg::cli {

void InputOptions::add(CLI::App* app) {
  const std::string g = "Input";
  app->add_option("--fx", intrinsics.fx, "depth images: focal length x [px]")->capture_default_str()->group(g);
  app->add_option("--fy", intrinsics.fy, "depth images: focal length y [px]")->capture_default_str()->group(g);
  app->add_option("--cx", intrinsics.cx, "depth images: principal point x [px]")->capture_default_str()->group(g);
  app->add_option("--cy", intrinsics.cy, "depth images: principal point y [px]")->capture_default_str()->group(g);
  app->add_option("--depth-scale", intrinsics.depth_scale, "depth images: units per metre (TUM 5000)")
      ->capture_default_str()
      ->group(g);
  app->add_option("--color", color, "depth images: colour image of the same size")->group(g);
  // Bounded so that the file-size limit derived from it (256 bytes a point) cannot overflow.
  app->add_option("--max-points", max_points, "refuse clouds with more points (1 to 1e12)")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1e12))
      ->group(g);
}

Cloud InputOptions::load(const std::string& path) const {
  protectInput(path);  // no output of this run may replace it
  if (!color.empty()) protectInput(color);
  LoadOptions lo;
  lo.max_points = max_points;
  Cloud cloud = formatFromPath(path) == CloudFormat::DepthImage ? loadDepthImage(path, intrinsics, color, lo)
                                                                : loadCloud(path, lo, intrinsics);
  // Every command refuses what no step of the method can use (docs/RELIABILITY.md), `info` included.
  requireUsableGeometry(cloud, path);
  return cloud;
}

void addParamOptions(CLI::App* app, const std::vector<ParamSpec>& specs, void* params, const std::string& group) {
  for (const ParamSpec& s : specs) {
    std::string help = s.help;
    std::ostringstream def;
    if (s.kind == ParamSpec::Kind::Choice) {
      def << s.choices[std::size_t(s.default_value)];
      help += " {";
      for (std::size_t i = 0; i < s.choices.size(); ++i) help += (i ? "|" : "") + s.choices[i];
      help += "}";
    } else if (s.kind == ParamSpec::Kind::Bool) {
      def << (s.default_value != 0 ? "true" : "false");
    } else {
      def << s.default_value;
      if (!s.unit.empty()) def << ' ' << s.unit;
    }
    help += " (default " + def.str() + ")";
    const ParamSpec spec = s;
    app->add_option_function<std::string>(
           "--" + s.name,
           [spec, params](const std::string& text) {
             double v = 0;
             if (spec.kind == ParamSpec::Kind::Choice) {
               auto it = std::find(spec.choices.begin(), spec.choices.end(), text);
               if (it == spec.choices.end()) throw InputError("--" + spec.name, "unknown value '" + text + "'");
               v = double(it - spec.choices.begin());
             } else if (spec.kind == ParamSpec::Kind::Bool) {
               if (text == "true" || text == "1" || text == "on")
                 v = 1;
               else if (text == "false" || text == "0" || text == "off")
                 v = 0;
               else
                 throw InputError("--" + spec.name, "expected true or false, got '" + text + "'");
             } else {
               std::size_t used = 0;
               try {
                 v = std::stod(text, &used);
               } catch (const std::exception&) {
                 used = 0;
               }
               if (used != text.size() || !std::isfinite(v))
                 throw InputError("--" + spec.name, "'" + text + "' is not a number");
               if (spec.kind == ParamSpec::Kind::Integer && v != std::floor(v))
                 throw InputError("--" + spec.name, "'" + text + "' is not a whole number");
             }
             // Compared as the member holds it (a float), like validateParams: a documented bound is in range.
             if (!spec.inRange(v)) {
               std::ostringstream os;
               os << "value " << text << " is out of range [" << spec.min_value << ", " << spec.max_value << "]";
               throw InputError("--" + spec.name, os.str());
             }
             spec.set(params, v);
           },
           help)
        ->type_name(s.kind == ParamSpec::Kind::Real      ? "NUM"
                    : s.kind == ParamSpec::Kind::Integer ? "INT"
                    : s.kind == ParamSpec::Kind::Bool    ? "BOOL"
                                                         : "NAME")
        ->group(group);
  }
}

namespace {

class TtyProgress : public Progress {
 public:
  void update(double fraction, std::string_view stage) override {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto now = std::chrono::steady_clock::now();
    const int pct = int(std::lround(100 * std::clamp(fraction, 0.0, 1.0)));
    if (pct == last_pct_ && stage == last_stage_ && now - last_ < std::chrono::milliseconds(200)) return;
    last_ = now;
    last_pct_ = pct;
    last_stage_ = std::string(stage);
    std::fprintf(stderr, "\r\033[K[%3d%%] %.*s", pct, int(stage.size()), stage.data());
    std::fflush(stderr);
    shown_ = true;
  }
  ~TtyProgress() override {
    if (shown_) std::fprintf(stderr, "\r\033[K");
  }

 private:
  std::mutex mutex_;
  std::chrono::steady_clock::time_point last_{};
  int last_pct_ = -1;
  std::string last_stage_;
  bool shown_ = false;
};

}  // namespace

void printLevelWarnings(const std::string& file, const LevelResult& r) {
  for (const std::string& w : r.warnings)
    std::fprintf(stderr, "furnigraph-cli: warning: %s: %s\n", printable(file).c_str(), w.c_str());
}

std::unique_ptr<Progress> makeProgress(const GlobalOptions& g) {
  if (g.quiet || !(g.progress || ::isatty(2))) return std::make_unique<Progress>();
  return std::make_unique<TtyProgress>();
}

namespace {

/// `j` with every string and key made printable (fg::printable), for a document holding text that
/// is not UTF-8 (a file name): nlohmann::json refuses to write such text.
nlohmann::json printableJson(const nlohmann::json& j) {
  if (j.is_string()) return printable(j.get_ref<const std::string&>());
  if (j.is_array()) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& v : j) out.push_back(printableJson(v));
    return out;
  }
  if (j.is_object()) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& [k, v] : j.items()) out[printable(k)] = printableJson(v);
    return out;
  }
  return j;
}

}  // namespace

std::string dumpJson(const nlohmann::json& doc) {
  try {
    return doc.dump(2) + "\n";
  } catch (const nlohmann::json::type_error&) {  // 316: a string that is not UTF-8
    return printableJson(doc).dump(2) + "\n";
  }
}

void writeStdout(const std::string& text) {
  std::cout << text << std::flush;
  if (!std::cout || std::fflush(stdout) != 0 || std::ferror(stdout))
    throw OutputError("standard output", std::string("cannot write: ") + std::strerror(errno ? errno : EIO));
}

void writeJson(const nlohmann::json& doc, const std::string& path, bool overwrite, OutputSet* set) {
  const std::string text = dumpJson(doc);
  if (path == "-") return writeStdout(text);
  auto write = [&](std::ostream& os) { os << text; };
  if (set)
    set->add(path, overwrite, write);
  else
    writeFileAtomically(path, overwrite, write);
}

nlohmann::json toJson(const Eigen::Vector3f& v) {
  return {v.x(), v.y(), v.z()};
}

nlohmann::json toJson(const Eigen::Isometry3f& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < 4; ++c) row.push_back(m.matrix()(r, c));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json paramsJson(const std::vector<ParamSpec>& specs, const void* params) {
  return nlohmann::json::parse(paramsJsonText(specs, params));
}

void checkOutputs(const std::vector<std::string>& paths, bool force) {
  for (const std::string& p : paths)
    if (!p.empty() && p != "-") (void)checkOutputPath(p, force);
}

void checkModelOutput(const std::string& out, const std::string& name, const std::string& cls, bool force) {
  namespace fs = std::filesystem;
  const std::string file = fs::path(out).filename().string();
  if (file.size() < 9 || file.substr(file.size() - 9) != ".fgm.json")
    throw InputError(out, "a model file's name ends in .fgm.json");
  if (const std::string why = plainNameProblem(name); !why.empty()) throw InputError("--name", why);
  if (!isValidUtf8(cls)) throw InputError("--class", "is not valid UTF-8");
  checkOutputs({out, (fs::path(out).parent_path() / (name + ".pcd")).string()}, force);
}

}  // namespace fg::cli
