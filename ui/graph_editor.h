// GraphEditor: the furniture graph drawn and edited in a QGraphicsView (issue 7; thesis Fig. 5.2,
// Fig. 5.4). Nodes have a shape per type (horizontal: a wide slab, vertical: an upright panel,
// leg: a disc), the main node a double outline and a star, edges are lines, opposite-side pairs
// dashed red arcs. Nodes are laid out as the furniture stands (an oblique view from its front:
// across, height, depth) and can be dragged. Edits go through AuthorSession::edit (undoable):
// the context menu and the keys E (edge between the two selected nodes), O (opposite pair),
// M (main node), Delete (remove), J (join: merge the two selected).
#pragma once

#include <map>

#include <QGraphicsView>
#include <QPointF>

#include "session.h"

class QGraphicsScene;

namespace fg::ui {

class GraphEditor : public QGraphicsView {
  Q_OBJECT
 public:
  explicit GraphEditor(AuthorSession* session, QWidget* parent = nullptr);
  ~GraphEditor() override;

  /// Selected node ids (ascending).
  QList<int> selectedNodes() const;
  /// Selects these nodes (shared selection; emits nothing).
  void setSelectedNodes(const QList<int>& ids);
  /// Where node `id` is drawn (scene coordinates), for tests.
  QPointF nodePosition(int id) const;
  /// The edit actions on the current selection (also the context menu and the keys). Each returns
  /// "" or the refusal message (also emitted as editRefused).
  QString toggleEdgeOfSelection();
  QString toggleOppositeOfSelection();
  QString setMainToSelection();
  QString removeSelection();
  QString mergeSelection();
  QString setFrontToSelection();  ///< the front faces along the selected V plane's outward normal

  /// Checkable actions on the two selected nodes (menus, the components dock's buttons): checked
  /// when the edge (the opposite pair) is there, so the action says whether it adds or removes.
  QAction* edgeAction() const { return edge_action_; }
  QAction* oppositeAction() const { return opposite_action_; }

  /// Zoom: 1 is 100 % (labels at the UI's font size); Ctrl+wheel zooms, F fits the graph to the
  /// view (what it does until the user zooms), Ctrl+0 is 100 %.
  double zoom() const;
  void setZoom(double z);
  void fitGraph();

  /// The default position of every node (before the user drags them).
  static std::map<int, QPointF> layout(const FurnitureGraph& g);

 signals:
  void selectionChangedByUser(const QList<int>& ids);
  void editRefused(const QString& message);

 protected:
  void keyPressEvent(QKeyEvent* event) override;
  void contextMenuEvent(QContextMenuEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;

 private:
  void rebuild();
  void updateActions();
  QString report(const QString& error);

  AuthorSession* s_;
  QGraphicsScene* scene_;
  std::map<int, QPointF> moved_;  ///< positions the user dragged nodes to (by id; cleared when the nodes change)
  std::size_t node_count_ = 0;
  bool syncing_ = false;
  bool fitted_ = true;  ///< the view fits the graph (until the user zooms)
  QAction* edge_action_ = nullptr;
  QAction* opposite_action_ = nullptr;
};

}  // namespace fg::ui
