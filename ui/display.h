// What the 3D view shows of an authoring session (issue 7): the cloud and one colour per point for
// each display mode, and the overlays (boxes, the front arrow). Pure functions of the session's
// state; the main window hands the result to CloudView.
#pragma once

#include <QColor>
#include <QList>
#include <QString>
#include <vector>

#include "cloud_view.h"
#include "session.h"

namespace fg::ui {

class ViewsModel;

enum class DisplayMode {
  ViewsLoaded,       ///< every view as its VIEWPOINT puts it, one colour per view
  ViewsRegistered,   ///< the levelled views after the ICP corrections, one colour per view
  Segmentation,      ///< the object of every view in its view's colour, the removed parts grey
  Merged,            ///< the merged object cloud, coloured by height
  ComponentsByType,  ///< the model's components: horizontal yellow, vertical green, legs red
  ComponentsEach,    ///< one colour per component
};
QString displayModeName(DisplayMode m);

struct Display {
  Cloud cloud;
  std::vector<std::uint32_t> colors;  ///< one per point; empty: colour by height
  std::vector<BoxOverlay> boxes;
  bool arrow = false;
  Eigen::Vector3f arrow_from = Eigen::Vector3f::Zero(), arrow_to = Eigen::Vector3f::Zero();
  /// For each point of `cloud`: the node it belongs to (-1 none); filled in the component modes.
  std::vector<int> node_of_point;
  QString summary;  ///< "3 views, 812,345 points"
};

/// Builds the display of `mode` (falls back to the furthest mode the session has results for).
/// `selected` nodes are drawn brighter with their boxes; `highlight` (input indices of the merged
/// cloud, e.g. a hovered histogram peak) is drawn white.
Display buildDisplay(const AuthorSession& s, const ViewsModel* views, DisplayMode mode, const QList<int>& selected,
                     const std::vector<int>* highlight = nullptr);

/// The best mode for what the session holds now (after a run).
DisplayMode naturalMode(const AuthorSession& s);
/// Whether the session can show `mode`.
bool modeAvailable(const AuthorSession& s, DisplayMode mode);

}  // namespace fg::ui
