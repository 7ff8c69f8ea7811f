// Detections against ground truth (docs/DETECTION.md "Evaluation").
#include "furnigraph/evaluate.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>

#include <nlohmann/json.hpp>

#include "furnigraph/error.h"

namespace fg {

std::vector<ParamSpec> EvaluationParams::describe() {
  ParamTable<EvaluationParams> t;
  t.integer("min-pixels", &EvaluationParams::min_pixels, "", 0, 1e9, "an object with fewer returns need not be found")
      .integer("min-main-pixels", &EvaluationParams::min_main_pixels, "", 0, 1e9,
               "nor one whose main surface shows fewer returns")
      .real("min-main-share", &EvaluationParams::min_main_share, "", 0, 1,
            "nor one that shows less of its main surface's area (organized scenes: the returns' footprints)")
      .real("hit-margin", &EvaluationParams::margin, "m", 0, 5,
            "a detection's centre this far outside a true box still hits it");
  return t.specs();
}

const char* verdictName(Verdict v) {
  switch (v) {
    case Verdict::TruePositive: return "true_positive";
    case Verdict::FalsePositive: return "false_positive";
    case Verdict::Ignored: return "ignored";
  }
  return "?";
}

SceneTruth readSceneTruth(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open the ground truth");
  std::stringstream ss;
  ss << in.rdbuf();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, std::string("not JSON: ") + e.what());
  }
  SceneTruth t;
  try {
    const std::string format = j.value("format", std::string());
    const bool annotation = format == "furnigraph-annotation";
    if (format != "furnigraph-sim-scene" && !annotation)
      throw InputError(path,
                       "not a scene ground truth (format is neither \"furnigraph-sim-scene\" nor "
                       "\"furnigraph-annotation\")");
    t.file = j.at("file").get<std::string>();
    t.split_name = j.value("split", std::string());
    if (j.contains("sensor") && j.at("sensor").contains("intrinsics")) {
      const auto& intr = j.at("sensor").at("intrinsics");
      t.fx = intr.at("fx").get<double>(), t.fy = intr.at("fy").get<double>();
      t.cx = intr.at("cx").get<double>(), t.cy = intr.at("cy").get<double>();
      if (!(t.fx > 0 && t.fy > 0 && std::isfinite(t.cx) && std::isfinite(t.cy)))
        throw InputError(path, "sensor.intrinsics: the focal lengths must be positive");
    }
    if (j.contains("cloud")) t.organized = j.at("cloud").value("organized", true);
    t.up = j.value("up", std::string());
    if (!t.up.empty() && t.up != "+z") throw InputError(path, "up: only \"+z\" is known");
    const auto& objs = j.at("objects");
    for (std::size_t k = 0; k < objs.size(); ++k) {
      const auto& o = objs[k];
      TruthObject x;
      x.kind = o.at("kind").get<std::string>();
      if (x.kind == "floor" || x.kind == "wall") continue;
      x.id = o.at("id").get<std::uint32_t>();
      x.cls = o.at("class").get<std::string>();
      x.instance = o.value("instance", std::string());
      x.split = o.value("split", std::string("tune"));
      if (x.split.empty()) x.split = "tune";
      const auto c = o.at("center"), s = o.at("size");
      x.box.center = Eigen::Vector3f(c.at(0).get<float>(), c.at(1).get<float>(), c.at(2).get<float>());
      x.box.size = Eigen::Vector3f(s.at(0).get<float>(), s.at(1).get<float>(), s.at(2).get<float>());
      x.box.yaw = o.at("yaw").get<float>();
      x.main_height = o.value("main_height", 0.0f);
      if (annotation) {
        // A hand annotation: the box and whether a detector could find the piece (its main
        // surface in view), said by the annotator; the pose is the box's.
        x.expected_given = true;
        x.expected = o.value("expected", true);
        x.pose = Eigen::Translation3f(x.box.center.x(), x.box.center.y(), 0.0f) *
                 Eigen::AngleAxisf(x.box.yaw, Eigen::Vector3f::UnitZ());
        if (!x.box.center.allFinite() || !x.box.size.allFinite() || !std::isfinite(x.box.yaw) ||
            !(x.box.size.array() > 0.0f).all())
          throw InputError(
              path, "objects[" + std::to_string(k) + "]: the box needs a finite centre and yaw and positive sizes");
        t.objects.push_back(x);
        continue;
      }
      const auto& pose = o.at("pose");
      const auto q = pose.at("rotation_wxyz"), tr = pose.at("translation");
      x.pose.linear() =
          Eigen::Quaternionf(q.at(0).get<float>(), q.at(1).get<float>(), q.at(2).get<float>(), q.at(3).get<float>())
              .normalized()
              .toRotationMatrix();
      x.pose.translation() = Eigen::Vector3f(tr.at(0).get<float>(), tr.at(1).get<float>(), tr.at(2).get<float>());
      for (const auto& part : o.at("parts")) {
        if (part.value("component", std::string()) != "horizontal" || x.has_main_part) continue;
        const auto lo = part.at("min_local"), hi = part.at("max_local");
        x.main_part =
            Eigen::AlignedBox3f(Eigen::Vector3f(lo.at(0).get<float>(), lo.at(1).get<float>(), lo.at(2).get<float>()),
                                Eigen::Vector3f(hi.at(0).get<float>(), hi.at(1).get<float>(), hi.at(2).get<float>()));
        x.has_main_part = true;
      }
      x.pixels = o.value("pixels", std::size_t(0));
      if (!x.box.center.allFinite() || !x.box.size.allFinite() || !std::isfinite(x.box.yaw))
        throw InputError(path, "objects[" + std::to_string(k) + "]: non-finite box");
      t.objects.push_back(x);
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, std::string("bad ground truth: ") + e.what());
  }
  return t;
}

std::string SceneTruth::split() const {
  if (!split_name.empty()) return split_name;
  for (const TruthObject& o : objects)
    if ((o.kind == "furniture" || o.kind == "distractor") && o.split == "validation") return "validation";
  return "tune";
}

PoseError poseError(const OrientedBox& d, const OrientedBox& t) {
  PoseError e;
  e.center = (d.center.head<2>() - t.center.head<2>()).norm();
  const bool dx = d.size.x() >= d.size.y(), tx = t.size.x() >= t.size.y();
  e.side_long = std::abs(d.size.head<2>().maxCoeff() - t.size.head<2>().maxCoeff());
  e.side_short = std::abs(d.size.head<2>().minCoeff() - t.size.head<2>().minCoeff());
  e.height = std::abs(d.size.z() - t.size.z());
  const float dyaw = d.yaw + (dx ? 0.0f : float(M_PI / 2)), tyaw = t.yaw + (tx ? 0.0f : float(M_PI / 2));
  const bool square = t.size.head<2>().minCoeff() > 0.95f * t.size.head<2>().maxCoeff();
  const float diff = std::abs(std::remainder(dyaw - tyaw, float(M_PI)));
  e.axis_deg = square ? 0.0f : diff * 180.0f / float(M_PI);
  return e;
}

void markExpected(SceneTruth& truth, const Cloud& scene, const EvaluationParams& p) {
  for (TruthObject& o : truth.objects) {
    if (o.expected_given) {  // an annotation says so itself; how much of its top shows is not measured
      o.expected = o.expected && o.kind == "furniture";
      o.main_share = 1.0f;
      continue;
    }
    // The main part's top face: within 3 cm of it in height and 3 cm inside its edges (the seat,
    // not the backrest at the seat's height seen from behind, nor a chest's front below its top).
    o.main_pixels = 0;
    o.main_area = 0.0f;
    o.main_share = 1.0f;
    if (scene.hasLabel() && o.has_main_part) {
      Eigen::AlignedBox3f top = o.main_part;
      top.min().z() = top.max().z() - 0.03f;
      top.max().z() += 0.03f;
      top.min().head<2>().array() += 0.03f;
      top.max().head<2>().array() -= 0.03f;
      const Eigen::Isometry3f to_local = o.pose.inverse();
      const Eigen::Vector3f up = o.pose.linear().col(2);
      // A return's footprint on the top: the pixel's solid angle cos^3(a) / (fx fy) (a: the ray's
      // angle off the optical axis, from the pixel's place in the image) times range^2, over the
      // cosine of the ray's incidence on the top (capped at 80 deg). Organized scenes only: the
      // grid gives the pixel; the levelled cloud's origin is the sensor.
      const bool area = scene.organized() && scene.width > 0;
      for (std::size_t i = 0; i < scene.size(); ++i) {
        if (scene.label[i] != o.id || !scene.points[i].allFinite() || !top.contains(to_local * scene.points[i]))
          continue;
        ++o.main_pixels;
        if (!area) continue;
        const double u = double(i % scene.width), v = double(i / scene.width);
        const double x = (u - truth.cx) / truth.fx, y = (v - truth.cy) / truth.fy;
        const double cos_a = 1.0 / std::sqrt(1.0 + x * x + y * y);
        const Eigen::Vector3f ray = scene.points[i] - scene.origin;
        const double r2 = double(ray.squaredNorm());
        const double cos_t = std::max(0.17, double(std::abs(ray.dot(up))) / std::sqrt(std::max(r2, 1e-12)));
        o.main_area += float(r2 * cos_a * cos_a * cos_a / (truth.fx * truth.fy) / cos_t);
      }
      const float full = std::max(top.sizes().x(), 0.0f) * std::max(top.sizes().y(), 0.0f);
      if (area && full > 0.0f) o.main_share = std::min(1.0f, o.main_area / full);
    }
    // A fused cloud's returns were decimated: its pieces are judged by what the views saw.
    o.expected = o.kind == "furniture" && o.pixels >= p.min_pixels &&
                 (!o.has_main_part || !scene.hasLabel() || !truth.organized ||
                  (o.main_pixels >= p.min_main_pixels && o.main_share >= p.min_main_share));
  }
}

namespace {

/// Is `xy` inside the box's floor rectangle grown by `margin`? Returns the distance to its centre, or -1.
float hit(const OrientedBox& b, const Eigen::Vector2f& xy, float margin) {
  const Eigen::Vector2f d = xy - b.center.head<2>();
  const float c = std::cos(b.yaw), s = std::sin(b.yaw);
  const float lx = c * d.x() + s * d.y(), ly = -s * d.x() + c * d.y();
  if (std::abs(lx) > 0.5f * b.size.x() + margin || std::abs(ly) > 0.5f * b.size.y() + margin) return -1.0f;
  return d.norm();
}

}  // namespace

SceneJudgement judgeDetections(const std::vector<Detection>& dets, const SceneTruth& truth,
                               const std::vector<std::string>& classes, const EvaluationParams& p) {
  SceneJudgement j;
  j.detections.resize(dets.size());
  std::vector<int> order(dets.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return dets[std::size_t(a)].score > dets[std::size_t(b)].score; });
  std::vector<char> found(truth.objects.size(), 0);
  for (int di : order) {
    const Detection& d = dets[std::size_t(di)];
    JudgedDetection& out = j.detections[std::size_t(di)];
    float best = -1.0f;
    for (std::size_t k = 0; k < truth.objects.size(); ++k) {
      const float h = hit(truth.objects[k].box, d.box.center.head<2>(), p.margin);
      if (h >= 0 && (best < 0 || h < best)) best = h, out.truth = int(k);
    }
    out.truth_class = out.truth >= 0 ? truth.objects[std::size_t(out.truth)].cls : "background";
    out.verdict = Verdict::FalsePositive;
    if (out.truth >= 0) {
      const TruthObject& o = truth.objects[std::size_t(out.truth)];
      if (o.kind == "furniture" && o.cls == d.cls && !found[std::size_t(out.truth)]) {
        found[std::size_t(out.truth)] = 1;
        out.verdict = o.expected ? Verdict::TruePositive : Verdict::Ignored;
      }
    }
  }
  for (std::size_t k = 0; k < truth.objects.size(); ++k) {
    const TruthObject& o = truth.objects[k];
    if (o.expected && !found[k] && std::find(classes.begin(), classes.end(), o.cls) != classes.end())
      j.missed.push_back(int(k));
  }
  return j;
}

void EvaluationTally::add(const SceneJudgement& j, const std::vector<Detection>& dets, const SceneTruth& truth) {
  for (std::size_t k = 0; k < dets.size(); ++k) {
    const JudgedDetection& jd = j.detections[k];
    if (jd.verdict == Verdict::Ignored) continue;
    ClassCounts& c = per_class[dets[k].cls];
    std::string row = jd.truth_class;
    if (jd.truth >= 0 && truth.objects[std::size_t(jd.truth)].kind != "furniture")
      row = truth.objects[std::size_t(jd.truth)].kind;
    ++confusion[row][dets[k].cls];
    if (jd.verdict == Verdict::TruePositive)
      ++c.tp, ++overall.tp;
    else
      ++c.fp, ++overall.fp;
  }
  for (int m : j.missed) {
    const TruthObject& o = truth.objects[std::size_t(m)];
    ++per_class[o.cls].fn;
    ++overall.fn;
    ++confusion[o.cls]["missed"];
  }
}

MissReason whyMissed(const DetectionResult& r, const ModelLibrary& lib, const TruthObject& piece,
                     const EvaluationParams& p, const DetectionParams& dp) {
  // Stages in the order a detection passes them; the furthest one any graph on the piece reached.
  enum Stage { kNoPlane, kNotCandidate, kRuledOut, kBelow, kTaken, kSecondary, kSuppressed };
  static const char* const kKinds[] = {"no_plane", "not_candidate", "ruled_out", "below_threshold",
                                       "taken",    "secondary",     "suppressed"};
  MissReason why{kKinds[kNoPlane], "no scene H on it"};
  int furthest = -1;
  auto reach = [&](int stage, std::string text) {
    if (stage <= furthest) return;
    furthest = stage;
    why = {kKinds[stage], std::move(text)};
  };
  char buf[256];
  for (std::size_t gi = 0; gi < r.graphs.size(); ++gi) {
    const SceneGraph& g = r.graphs[gi];
    const Component& h = r.components[std::size_t(g.main)];
    if (hit(piece.box, h.center.head<2>(), p.margin) < 0) continue;
    const ModelComparison* best_main = nullptr;  // the piece's class: best main-node similarity
    const ModelComparison* best_kept = nullptr;  // ... best decision of a subgraph not ruled out
    const ModelComparison* winner = nullptr;     // another class: its best decision
    for (const ModelComparison& mc : r.comparisons[gi]) {
      const bool same = lib.models[std::size_t(mc.model)].cls == piece.cls;
      if (same && (!best_main || mc.main.s > best_main->main.s)) best_main = &mc;
      if (same && mc.best >= 0 && (!best_kept || mc.decision > best_kept->decision)) best_kept = &mc;
      if (!same && mc.best >= 0 && (!winner || mc.decision > winner->decision)) winner = &mc;
    }
    const auto name = [&](const ModelComparison* mc) { return lib.models[std::size_t(mc->model)].name.c_str(); };
    if (!best_main) {
      reach(kNotCandidate, "no model of its class");
      continue;
    }
    std::snprintf(buf, sizeof buf, "H%d: best main-node similarity %.2f (%s)", g.main, double(best_main->main.s),
                  name(best_main));
    if (!best_main->candidate) {
      reach(kNotCandidate, buf);
      continue;
    }
    if (!best_kept) {
      const ModelComparison* c = best_main;
      std::snprintf(buf, sizeof buf, "H%d: %s ruled out: %s", g.main, name(c), c->rejection.c_str());
      reach(kRuledOut, buf);
      continue;
    }
    if (best_kept->decision < dp.detection_threshold) {
      std::snprintf(buf, sizeof buf, "H%d: best score %.3f (%s) below the threshold", g.main,
                    double(best_kept->decision), name(best_kept));
      reach(kBelow, buf);
      continue;
    }
    if (winner && winner->decision > best_kept->decision) {
      std::snprintf(buf, sizeof buf, "H%d: taken by %s (%.3f) over %s (%.3f)", g.main, name(winner),
                    double(winner->decision), name(best_kept), double(best_kept->decision));
      reach(kTaken, buf);
      continue;
    }
    if (g.secondary_to >= 0) {
      std::snprintf(buf, sizeof buf, "H%d: secondary to H%d", g.main, g.secondary_to);
      reach(kSecondary, buf);
      continue;
    }
    std::snprintf(buf, sizeof buf, "H%d: %s (%.3f) suppressed as a duplicate of a better detection", g.main,
                  name(best_kept), double(best_kept->decision));
    reach(kSuppressed, buf);
  }
  return why;
}

}  // namespace fg
