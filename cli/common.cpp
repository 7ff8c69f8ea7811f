#include "common.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <mutex>

#include <unistd.h>

#include "furnigraph/error.h"
#include "furnigraph/model.h"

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
  app->add_option("--max-points", max_points, "refuse clouds with more points")->capture_default_str()->group(g);
}

Cloud InputOptions::load(const std::string& path) const {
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
               if (text == "true" || text == "1" || text == "on") v = 1;
               else if (text == "false" || text == "0" || text == "off") v = 0;
               else throw InputError("--" + spec.name, "expected true or false, got '" + text + "'");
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
             if (v < spec.min_value || v > spec.max_value) {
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

std::unique_ptr<Progress> makeProgress(const GlobalOptions& g) {
  if (g.quiet || !(g.progress || ::isatty(2))) return std::make_unique<Progress>();
  return std::make_unique<TtyProgress>();
}

OutputFolder::OutputFolder(std::string path) : path_(std::move(path)) {
  if (path_.empty()) return;
  std::error_code ec;
  if (std::filesystem::exists(path_, ec)) {
    if (!std::filesystem::is_directory(path_, ec)) throw InputError(path_, "exists and is not a folder");
    return;
  }
  std::filesystem::create_directories(path_, ec);
  if (ec) throw OutputError(path_, "cannot create the folder: " + ec.message());
  made_ = true;
}

OutputFolder::~OutputFolder() {
  std::error_code ec;
  if (made_) std::filesystem::remove_all(path_, ec);
}

void writeJson(const nlohmann::json& doc, const std::string& path, bool overwrite, OutputSet* set) {
  if (path == "-") {
    std::cout << doc.dump(2) << "\n";
    return;
  }
  auto write = [&](std::ostream& os) { os << doc.dump(2) << "\n"; };
  if (set) set->add(path, overwrite, write);
  else writeFileAtomically(path, overwrite, write);
}

nlohmann::json toJson(const Eigen::Vector3f& v) { return {v.x(), v.y(), v.z()}; }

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
  nlohmann::json j = nlohmann::json::object();
  for (const ParamSpec& s : specs) {
    const double v = s.get(params);
    if (s.kind == ParamSpec::Kind::Choice) j[s.name] = s.choices[std::size_t(v)];
    else if (s.kind == ParamSpec::Kind::Bool) j[s.name] = v != 0;
    else j[s.name] = v;
  }
  return j;
}

void checkModelOutput(const std::string& out, const std::string& name, bool force) {
  namespace fs = std::filesystem;
  const std::string file = fs::path(out).filename().string();
  if (file.size() < 9 || file.substr(file.size() - 9) != ".fgm.json")
    throw InputError(out, "a model file's name ends in .fgm.json");
  if (name.empty() || name.find('/') != std::string::npos) throw InputError("--name", "expected a plain name");
  const fs::path cloud_path = fs::path(out).parent_path() / (name + ".pcd");
  std::error_code ec;
  if (!force && fs::exists(out, ec)) throw InputError(out, "already exists (use --force to replace it)");
  if (!force && fs::exists(cloud_path, ec)) throw InputError(cloud_path.string(), "already exists (use --force to replace it)");
}

}  // namespace fg::cli
