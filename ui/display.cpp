#include "display.h"

#include <QLocale>

#include "item_models.h"
#include "widgets.h"

namespace fg::ui {
namespace {

QColor lighter(const QColor& c) {
  return c.lighter(150);
}
constexpr std::uint32_t kGrey = 0x6c6f75u, kDim = 0x3d4046u;

void append(Display& d, const Cloud& c, const Eigen::Isometry3f& t, std::uint32_t color, const std::vector<int>* only,
            std::uint32_t other) {
  std::vector<char> in;
  if (only) {
    in.assign(c.size(), 0);
    for (int i : *only)
      if (i >= 0 && std::size_t(i) < c.size()) in[std::size_t(i)] = 1;
  }
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!c.points[i].allFinite()) continue;
    d.cloud.points.push_back(t * c.points[i]);
    d.colors.push_back(!only || in[i] ? color : other);
  }
}

QColor componentColor(int k) {
  return QColor::fromHsv((k * 47) % 360, 200, 235);
}

}  // namespace

QString displayModeName(DisplayMode m) {
  switch (m) {
    case DisplayMode::ViewsLoaded: return QObject::tr("Views as loaded");
    case DisplayMode::ViewsRegistered: return QObject::tr("Views registered");
    case DisplayMode::Segmentation: return QObject::tr("Object vs removed");
    case DisplayMode::Merged: return QObject::tr("Merged cloud");
    case DisplayMode::ComponentsByType: return QObject::tr("Components by type");
    case DisplayMode::ComponentsEach: return QObject::tr("Components, one colour each");
  }
  return {};
}

bool modeAvailable(const AuthorSession& s, DisplayMode mode) {
  const bool views = s.viewCount() > 0;
  const bool reg = s.shownStage() >= Stage::Registered && !s.levelledViews().empty();
  const bool merged = !s.result().registration.merged.empty();
  switch (mode) {
    case DisplayMode::ViewsLoaded: return views;
    case DisplayMode::ViewsRegistered:
    case DisplayMode::Segmentation: return reg;
    case DisplayMode::Merged: return merged;
    case DisplayMode::ComponentsByType:
    case DisplayMode::ComponentsEach: return merged && (s.hasGraph() || !s.result().extraction.components.empty());
  }
  return false;
}

DisplayMode naturalMode(const AuthorSession& s) {
  if (modeAvailable(s, DisplayMode::ComponentsByType)) return DisplayMode::ComponentsByType;
  if (modeAvailable(s, DisplayMode::Merged) && s.shownStage() >= Stage::Extracted) return DisplayMode::Merged;
  if (modeAvailable(s, DisplayMode::ViewsRegistered)) return DisplayMode::ViewsRegistered;
  return DisplayMode::ViewsLoaded;
}

Display buildDisplay(const AuthorSession& s, const ViewsModel* views, DisplayMode mode, const QList<int>& selected,
                     const std::vector<int>* highlight) {
  Display d;
  if (!modeAvailable(s, mode)) mode = naturalMode(s);
  if (!modeAvailable(s, mode)) return d;
  const AuthorResult& r = s.result();
  auto visible = [&](int k) { return !views || views->visible(k); };
  switch (mode) {
    case DisplayMode::ViewsLoaded:
      for (int k = 0; k < s.viewCount(); ++k)
        if (visible(k)) {
          const Cloud& c = s.rawViews()[std::size_t(k)];
          append(d, c, c.viewpoint.matrix(), packRgb(ViewsModel::paletteColor(k)), nullptr, 0);
        }
      break;
    case DisplayMode::ViewsRegistered:
    case DisplayMode::Segmentation:
      for (int k = 0; k < s.viewCount() && std::size_t(k) < s.levelledViews().size(); ++k) {
        if (!visible(k)) continue;
        const bool seg = mode == DisplayMode::Segmentation;
        const Eigen::Isometry3f t = std::size_t(k) < r.registration.views.size()
                                        ? r.registration.views[std::size_t(k)].correction
                                        : Eigen::Isometry3f::Identity();
        const std::vector<int>* obj =
            seg && std::size_t(k) < r.views.size() ? &r.views[std::size_t(k)].segment.object : nullptr;
        append(d, s.levelledViews()[std::size_t(k)], t, packRgb(ViewsModel::paletteColor(k)), obj, seg ? kGrey : 0);
      }
      break;
    case DisplayMode::Merged: d.cloud = r.registration.merged; break;
    case DisplayMode::ComponentsByType:
    case DisplayMode::ComponentsEach: {
      d.cloud = r.registration.merged;
      d.colors.assign(d.cloud.size(), selected.isEmpty() ? kGrey : kDim);
      d.node_of_point.assign(d.cloud.size(), -1);
      const bool each = mode == DisplayMode::ComponentsEach;
      if (s.hasGraph()) {
        for (const Node& n : s.graph().nodes) {
          const bool sel = selected.contains(n.id);
          QColor c = each ? componentColor(n.id) : typeColor(n.type);
          if (!selected.isEmpty() && !sel) c = c.darker(170);
          if (sel) c = lighter(c);
          if (n.indices)
            for (int i : *n.indices)
              if (i >= 0 && std::size_t(i) < d.cloud.size())
                d.colors[std::size_t(i)] = packRgb(c), d.node_of_point[std::size_t(i)] = n.id;
          if (sel || selected.isEmpty())
            d.boxes.push_back({n.box, sel ? QColor(Qt::white) : typeColor(n.type).darker(120), sel ? 2.5f : 1.0f});
        }
        // The front: an arrow from the main node's centre along the front direction.
        if (const Node* m = s.graph().node(s.graph().mainNode())) {
          const float reach = 0.6f * std::max(m->box.size.x(), m->box.size.y()) + 0.25f;
          d.arrow = true;
          d.arrow_from = Eigen::Vector3f(m->center.x(), m->center.y(), m->features.height + 0.02f);
          d.arrow_to = d.arrow_from + reach * Eigen::Vector3f(s.graph().front.x(), s.graph().front.y(), 0);
        }
      } else {
        for (const Component& c : r.extraction.components) {
          const QColor col = each ? componentColor(c.id) : typeColor(c.type);
          for (int i : c.indices)
            if (i >= 0 && std::size_t(i) < d.cloud.size()) d.colors[std::size_t(i)] = packRgb(col);
          d.boxes.push_back({c.box, typeColor(c.type).darker(120), 1.0f});
        }
      }
      break;
    }
  }
  if (highlight &&
      (mode == DisplayMode::Merged || mode == DisplayMode::ComponentsByType || mode == DisplayMode::ComponentsEach)) {
    if (d.colors.empty()) d.colors.assign(d.cloud.size(), kGrey);
    for (int i : *highlight)
      if (i >= 0 && std::size_t(i) < d.colors.size()) d.colors[std::size_t(i)] = 0xffffffu;
  }
  d.cloud.width = std::uint32_t(d.cloud.points.size());
  d.cloud.height = 1;
  d.summary = QObject::tr("%1 · %2 points").arg(displayModeName(mode), QLocale().toString(qulonglong(d.cloud.size())));
  return d;
}

}  // namespace fg::ui
