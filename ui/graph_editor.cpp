#include "graph_editor.h"

#include <QWheelEvent>

#include <QAction>

#include <algorithm>
#include <cmath>

#include <QContextMenuEvent>
#include <QGraphicsEllipseItem>
#include <QGraphicsPathItem>
#include <QGraphicsRectItem>
#include <QGraphicsScene>
#include <QGraphicsSimpleTextItem>
#include <QKeyEvent>
#include <QMenu>
#include <QPainter>
#include <QPainterPath>
#include <QStyle>
#include <QStyleOptionGraphicsItem>

#include "furnigraph/graph_edit.h"
#include "item_models.h"

namespace fg::ui {
namespace {

constexpr double kScale = 260.0;  // px per metre of the furniture
constexpr int kIdRole = 0;        // QGraphicsItem::data key of a node's id

/// A node: its shape per type, movable and selectable; moving it redraws its edges.
class NodeItem : public QGraphicsPathItem {
 public:
  NodeItem(const Node& n, std::function<void()> moved) : moved_(std::move(moved)) {
    QPainterPath path;
    switch (n.type) {
      case ComponentType::Horizontal: path.addRoundedRect(-34, -12, 68, 24, 4, 4); break;
      case ComponentType::Vertical: path.addRoundedRect(-13, -30, 26, 60, 4, 4); break;
      case ComponentType::Leg: path.addEllipse(-15, -15, 30, 30); break;
    }
    if (n.main) {
      QPainterPath outer;
      const QRectF r = path.boundingRect().adjusted(-5, -5, 5, 5);
      outer.addRoundedRect(r, 7, 7);
      path.addPath(outer);
      path.setFillRule(Qt::WindingFill);
    }
    setPath(path);
    setBrush(typeColor(n.type));
    setPen(QPen(Qt::black, n.main ? 2.0 : 1.2));
    setFlags(ItemIsMovable | ItemIsSelectable | ItemSendsGeometryChanges);
    setData(kIdRole, n.id);
    setZValue(2);
    setToolTip(QStringLiteral("%1 %2 (%3)\nheight %4 m, area %5 m²")
                   .arg(n.id)
                   .arg(QString::fromStdString(n.label), typeName(n.type))
                   .arg(n.features.height, 0, 'f', 3)
                   .arg(n.features.area, 0, 'f', 3));
    auto* text =
        new QGraphicsSimpleTextItem(QStringLiteral("%1%2 %3").arg(n.id).arg(n.main ? QStringLiteral("★") : QString(),
                                                                            QString::fromStdString(n.label)),
                                    this);
    // The UI's own font: at 100 % (GraphEditor::zoom 1) the labels read as the rest of the window.
    const QRectF br = text->boundingRect();
    // A light plate under the label so that edges do not run through it.
    auto* plate = new QGraphicsRectItem(
        QRectF(-br.width() / 2 - 2, path.boundingRect().bottom() + 1, br.width() + 4, br.height() + 2), this);
    plate->setBrush(QColor(250, 250, 247, 225));
    plate->setPen(Qt::NoPen);
    text->setParentItem(plate);
    text->setPos(-br.width() / 2, path.boundingRect().bottom() + 2);
  }
  void paint(QPainter* p, const QStyleOptionGraphicsItem* o, QWidget* w) override {
    if (isSelected()) {
      p->setPen(QPen(QColor(30, 110, 230), 3.0));
      p->drawRect(boundingRect().adjusted(-2, -2, 2, 2));
    }
    QStyleOptionGraphicsItem plain(*o);
    plain.state &= ~QStyle::State_Selected;  // our own highlight, not Qt's dashed box
    QGraphicsPathItem::paint(p, &plain, w);
  }

 protected:
  QVariant itemChange(GraphicsItemChange change, const QVariant& value) override {
    if (change == ItemPositionHasChanged && moved_) moved_();
    return QGraphicsPathItem::itemChange(change, value);
  }

 private:
  std::function<void()> moved_;
};

}  // namespace

GraphEditor::GraphEditor(AuthorSession* session, QWidget* parent) : QGraphicsView(parent), s_(session) {
  scene_ = new QGraphicsScene(this);
  setScene(scene_);
  setRenderHint(QPainter::Antialiasing);
  setDragMode(QGraphicsView::RubberBandDrag);
  setBackgroundBrush(QColor(250, 250, 247));
  setMinimumSize(240, 200);
  edge_action_ = new QAction(tr("Edge between the two"), this);
  edge_action_->setCheckable(true);
  edge_action_->setShortcut(QKeySequence(Qt::Key_E));
  edge_action_->setShortcutContext(Qt::WidgetShortcut);
  opposite_action_ = new QAction(tr("Opposite sides"), this);
  opposite_action_->setCheckable(true);
  opposite_action_->setShortcut(QKeySequence(Qt::Key_O));
  opposite_action_->setShortcutContext(Qt::WidgetShortcut);
  connect(edge_action_, &QAction::triggered, this, [this] { toggleEdgeOfSelection(); });
  connect(opposite_action_, &QAction::triggered, this, [this] { toggleOppositeOfSelection(); });
  connect(s_, &AuthorSession::graphChanged, this, &GraphEditor::rebuild);
  connect(scene_, &QGraphicsScene::selectionChanged, this, [this] {
    updateActions();
    if (!syncing_) emit selectionChangedByUser(selectedNodes());
  });
  rebuild();
}

void GraphEditor::updateActions() {
  // The two actions show the state of the pair selected: checked = there, so triggering removes.
  const QList<int> s = selectedNodes();
  const FurnitureGraph& g = s_->graph();
  const bool two = s.size() == 2;
  const int a = two ? s[0] : -1, b = two ? s[1] : -1;
  const bool edge =
      two && std::any_of(g.edges.begin(), g.edges.end(), [&](const Edge& e) { return e.a == a && e.b == b; });
  const bool opposite = two && std::any_of(g.opposite.begin(), g.opposite.end(),
                                           [&](const auto& p) { return p.first == a && p.second == b; });
  const Node *na = two ? g.node(a) : nullptr, *nb = two ? g.node(b) : nullptr;
  const bool planes = na && nb && na->type == ComponentType::Vertical && nb->type == ComponentType::Vertical;
  edge_action_->setEnabled(two);
  edge_action_->setChecked(edge);
  edge_action_->setText(!two   ? tr("Edge (select two nodes)")
                        : edge ? tr("Remove edge %1–%2").arg(a).arg(b)
                               : tr("Add edge %1–%2").arg(a).arg(b));
  opposite_action_->setEnabled(two && (planes || opposite));
  opposite_action_->setChecked(opposite);
  opposite_action_->setText(!two       ? tr("Opposite (select two vertical planes)")
                            : opposite ? tr("Unmark %1–%2 as opposite").arg(a).arg(b)
                                       : tr("Mark %1–%2 as opposite").arg(a).arg(b));
}

double GraphEditor::zoom() const {
  return transform().m11();
}

void GraphEditor::setZoom(double z) {
  z = std::clamp(z, 0.1, 8.0);
  const double f = z / zoom();
  scale(f, f);
  fitted_ = false;
}

void GraphEditor::fitGraph() {
  fitInView(scene_->sceneRect(), Qt::KeepAspectRatio);
  fitted_ = true;
}

void GraphEditor::wheelEvent(QWheelEvent* event) {
  if (!(event->modifiers() & Qt::ControlModifier)) {
    QGraphicsView::wheelEvent(event);
    return;
  }
  setTransformationAnchor(QGraphicsView::AnchorUnderMouse);
  setZoom(zoom() * std::pow(1.15, event->angleDelta().y() / 120.0));
  setTransformationAnchor(QGraphicsView::AnchorViewCenter);
  event->accept();
}

GraphEditor::~GraphEditor() {
  // The scene deletes its items after this: their deselection must not reach the window.
  syncing_ = true;
  scene_->blockSignals(true);
}

std::map<int, QPointF> GraphEditor::layout(const FurnitureGraph& g) {
  // The furniture as seen obliquely from its front: across (right of a viewer facing it), up, and
  // depth (away from the viewer) shifted up-right so that front and back legs do not coincide.
  std::map<int, QPointF> pos;
  if (g.nodes.empty()) return pos;
  const Eigen::Vector2f f = g.front.norm() > 1e-6f ? g.front.normalized() : Eigen::Vector2f(0, -1);
  const Eigen::Vector2f right(-f.y(), f.x());  // a viewer facing the front: its right is the furniture's left
  Eigen::Vector3f mid = Eigen::Vector3f::Zero();
  for (const Node& n : g.nodes) mid += n.center;
  mid /= float(g.nodes.size());
  for (const Node& n : g.nodes) {
    const Eigen::Vector2f d = (n.center - mid).head<2>();
    const double across = -double(d.dot(right)), depth = -double(d.dot(f)), up = double(n.center.z());
    pos[n.id] = QPointF(kScale * (across + 0.45 * depth), -kScale * (up + 0.30 * depth));
  }
  // Nodes drawn on top of each other are pushed apart (a few relaxation sweeps).
  for (int it = 0; it < 40; ++it) {
    bool moved = false;
    for (auto a = pos.begin(); a != pos.end(); ++a)
      for (auto b = std::next(a); b != pos.end(); ++b) {
        QPointF d = b->second - a->second;
        const double dist = std::hypot(d.x(), d.y());
        const double need = 70.0;
        if (dist >= need) continue;
        if (dist < 1e-6) d = QPointF(1, 0.3);
        const QPointF step = d / std::max(dist, 1e-6) * (0.5 * (need - dist) + 0.5);
        a->second -= step;
        b->second += step;
        moved = true;
      }
    if (!moved) break;
  }
  return pos;
}

void GraphEditor::rebuild() {
  const QList<int> selected = selectedNodes();
  syncing_ = true;
  scene_->clear();
  const FurnitureGraph& g = s_->graph();
  if (g.nodes.size() != node_count_) moved_.clear();  // ids were renumbered
  node_count_ = g.nodes.size();
  if (g.nodes.empty()) {
    auto* t = scene_->addSimpleText(tr("No graph yet: run the pipeline (Pipeline > Run all) or open a model."));
    t->setBrush(QColor(110, 110, 110));
    syncing_ = false;
    return;
  }
  const std::map<int, QPointF> pos = layout(g);
  // Edges and opposite markers are redrawn when a node moves.
  auto* edges = new QGraphicsPathItem;
  auto* opposite = new QGraphicsPathItem;
  edges->setPen(QPen(QColor(60, 60, 60), 1.6));
  QPen dash(QColor(200, 40, 40), 1.8, Qt::DashLine);
  opposite->setPen(dash);
  edges->setZValue(0);
  opposite->setZValue(1);
  scene_->addItem(edges);
  scene_->addItem(opposite);
  // The node items, shared with the closures that redraw the edges when a node is dragged.
  auto shared_items = std::make_shared<std::map<int, NodeItem*>>();
  auto redraw_shared = [edges, opposite, session = s_, shared_items]() {
    const FurnitureGraph& gg = session->graph();
    QPainterPath e, o;
    for (const Edge& ed : gg.edges) {
      auto a = shared_items->find(ed.a), b = shared_items->find(ed.b);
      if (a == shared_items->end() || b == shared_items->end()) continue;
      e.moveTo(a->second->pos());
      e.lineTo(b->second->pos());
    }
    for (const auto& [x, y] : gg.opposite) {
      auto a = shared_items->find(x), b = shared_items->find(y);
      if (a == shared_items->end() || b == shared_items->end()) continue;
      // An arc bulging above the two nodes with a cross at its middle (Fig. 5.4's marker).
      const QPointF pa = a->second->pos(), pb = b->second->pos();
      const QPointF mid = 0.5 * (pa + pb) + QPointF(0, -40);
      o.moveTo(pa);
      o.quadTo(mid, pb);
      const QPointF top = 0.25 * pa + 0.5 * mid + 0.25 * pb;
      o.moveTo(top + QPointF(-6, -5));
      o.lineTo(top + QPointF(6, 5));
      o.moveTo(top + QPointF(-6, 5));
      o.lineTo(top + QPointF(6, -5));
    }
    edges->setPath(e);
    opposite->setPath(o);
  };
  for (const Node& n : g.nodes) {
    auto* item = new NodeItem(n, [this, id = n.id, redraw_shared, shared_items]() {
      redraw_shared();
      if (!syncing_) moved_[id] = (*shared_items)[id]->pos();
    });
    scene_->addItem(item);
    (*shared_items)[n.id] = item;
  }
  for (auto& [id, item] : *shared_items) {
    auto m = moved_.find(id);
    item->setPos(m != moved_.end() ? m->second : pos.at(id));
    item->setSelected(selected.contains(id));
  }
  redraw_shared();
  // The front: an arrow under the drawing pointing at the viewer ("front" faces us in this layout).
  const QRectF bounds = scene_->itemsBoundingRect();
  auto* front = scene_->addSimpleText(tr("front ↓ (faces the viewer)"));
  front->setBrush(QColor(120, 120, 120));
  front->setPos(bounds.center().x() - front->boundingRect().width() / 2, bounds.bottom() + 16);
  scene_->setSceneRect(scene_->itemsBoundingRect().adjusted(-30, -30, 30, 30));
  if (fitted_) fitGraph();
  syncing_ = false;
  updateActions();
}

void GraphEditor::resizeEvent(QResizeEvent* event) {
  QGraphicsView::resizeEvent(event);
  if (fitted_) fitGraph();
}

QList<int> GraphEditor::selectedNodes() const {
  QList<int> ids;
  for (QGraphicsItem* it : scene_->selectedItems())
    if (it->data(kIdRole).isValid()) ids.push_back(it->data(kIdRole).toInt());
  std::sort(ids.begin(), ids.end());
  return ids;
}

void GraphEditor::setSelectedNodes(const QList<int>& ids) {
  syncing_ = true;
  for (QGraphicsItem* it : scene_->items())
    if (it->data(kIdRole).isValid()) it->setSelected(ids.contains(it->data(kIdRole).toInt()));
  syncing_ = false;
}

QPointF GraphEditor::nodePosition(int id) const {
  for (QGraphicsItem* it : scene_->items())
    if (it->data(kIdRole).isValid() && it->data(kIdRole).toInt() == id) return it->pos();
  return {};
}

QString GraphEditor::report(const QString& error) {
  if (!error.isEmpty()) emit editRefused(error);
  return error;
}

QString GraphEditor::toggleEdgeOfSelection() {
  const QList<int> s = selectedNodes();
  if (s.size() != 2) return report(tr("select two nodes to add or remove the edge between them"));
  return report(s_->edit(tr("Edge %1–%2").arg(s[0]).arg(s[1]), [&](FurnitureGraph& g) { toggleEdge(g, s[0], s[1]); }));
}

QString GraphEditor::toggleOppositeOfSelection() {
  const QList<int> s = selectedNodes();
  if (s.size() != 2) return report(tr("select two vertical planes to mark or unmark them as opposite sides"));
  return report(s_->edit(tr("Opposite pair %1–%2").arg(s[0]).arg(s[1]),
                         [&](FurnitureGraph& g) { toggleOpposite(g, s[0], s[1]); }));
}

QString GraphEditor::setMainToSelection() {
  const QList<int> s = selectedNodes();
  if (s.size() != 1) return report(tr("select one horizontal node to make it the main node"));
  return report(s_->edit(tr("Main node %1").arg(s[0]), [&](FurnitureGraph& g) { setMainNode(g, s[0]); }));
}

QString GraphEditor::removeSelection() {
  QList<int> s = selectedNodes();
  if (s.isEmpty()) return report(tr("select the nodes to remove"));
  std::sort(s.begin(), s.end(), std::greater<int>());  // highest first: removing renumbers the later ones
  return report(s_->edit(s.size() == 1 ? tr("Remove node %1").arg(s[0]) : tr("Remove %1 nodes").arg(s.size()),
                         [&](FurnitureGraph& g) {
                           for (int id : s) removeNode(g, id);
                         }));
}

QString GraphEditor::mergeSelection() {
  const QList<int> s = selectedNodes();
  if (s.size() != 2) return report(tr("select two nodes of one type to merge them"));
  return report(
      s_->edit(tr("Merge nodes %1 and %2").arg(s[0]).arg(s[1]), [&](FurnitureGraph& g) { mergeNodes(g, s[0], s[1]); }));
}

QString GraphEditor::setFrontToSelection() {
  const QList<int> s = selectedNodes();
  const Node* n = s.size() == 1 ? s_->graph().node(s[0]) : nullptr;
  if (!n || n->type != ComponentType::Vertical)
    return report(tr("select one vertical plane: the front faces along its outward normal"));
  const Eigen::Vector2f f = n->normal.head<2>();
  return report(s_->edit(tr("Front along node %1").arg(s[0]), [&](FurnitureGraph& g) { setFront(g, f); }));
}

void GraphEditor::keyPressEvent(QKeyEvent* event) {
  switch (event->key()) {
    case Qt::Key_E: toggleEdgeOfSelection(); return;
    case Qt::Key_O: toggleOppositeOfSelection(); return;
    case Qt::Key_F: fitGraph(); return;
    case Qt::Key_0:
      if (event->modifiers() & Qt::ControlModifier) {
        setZoom(1.0);
        return;
      }
      break;
    case Qt::Key_M: setMainToSelection(); return;
    case Qt::Key_J: mergeSelection(); return;
    case Qt::Key_Delete:
    case Qt::Key_Backspace: removeSelection(); return;
    default: QGraphicsView::keyPressEvent(event);
  }
}

void GraphEditor::contextMenuEvent(QContextMenuEvent* event) {
  if (QGraphicsItem* it = itemAt(event->pos())) {
    QGraphicsItem* node = it->data(kIdRole).isValid() ? it : it->parentItem();
    if (node && node->data(kIdRole).isValid() && !node->isSelected()) {
      scene_->clearSelection();
      node->setSelected(true);
    }
  }
  const QList<int> s = selectedNodes();
  QMenu menu(this);
  const bool two = s.size() == 2, one = s.size() == 1;
  updateActions();
  menu.addAction(edge_action_);
  menu.addAction(opposite_action_);
  menu.addAction(tr("Merge the two nodes\tJ"), this, &GraphEditor::mergeSelection)->setEnabled(two);
  menu.addSeparator();
  menu.addAction(tr("Set as main node\tM"), this, &GraphEditor::setMainToSelection)->setEnabled(one);
  menu.addAction(tr("Front faces along this plane"), this, &GraphEditor::setFrontToSelection)->setEnabled(one);
  QMenu* type = menu.addMenu(tr("Type"));
  type->setEnabled(one);
  for (ComponentType t : {ComponentType::Horizontal, ComponentType::Vertical, ComponentType::Leg})
    type->addAction(typeName(t), this, [this, s, t] {
      report(s_->edit(tr("Node %1 becomes %2").arg(s.value(0)).arg(typeName(t)),
                      [&](FurnitureGraph& g) { setNodeType(g, s.value(0), t); }));
    });
  menu.addSeparator();
  menu.addAction(tr("Remove\tDel"), this, &GraphEditor::removeSelection)->setEnabled(!s.isEmpty());
  menu.addSeparator();
  menu.addAction(tr("Fit the graph\tF"), this, &GraphEditor::fitGraph);
  menu.addAction(tr("Actual size (100 %)\tCtrl+0"), this, [this] { setZoom(1.0); });
  menu.exec(event->globalPos());
}

}  // namespace fg::ui
