#include "item_models.h"

#include <cmath>

#include <QFileInfo>
#include <QFont>

#include "furnigraph/graph_edit.h"

namespace fg::ui {

QColor typeColor(ComponentType t) {
  switch (t) {
    case ComponentType::Horizontal: return QColor(240, 200, 40);
    case ComponentType::Vertical: return QColor(60, 170, 70);
    case ComponentType::Leg: return QColor(215, 50, 40);
  }
  return Qt::gray;
}

QString typeName(ComponentType t) {
  return QString::fromLatin1(componentTypeName(t));
}

namespace {

QString num(double v, int decimals) {
  return QString::number(v, 'f', decimals);
}
QString vec(const Eigen::Vector3f& v, int decimals) {
  return QStringLiteral("%1, %2, %3").arg(num(v.x(), decimals), num(v.y(), decimals), num(v.z(), decimals));
}

}  // namespace

// ---------------------------------------------------------------------------------------------
ViewsModel::ViewsModel(AuthorSession* session, QObject* parent) : QAbstractTableModel(parent), s_(session) {
  connect(s_, &AuthorSession::viewsChanged, this, &ViewsModel::reset);
  connect(s_, &AuthorSession::stageChanged, this, [this] {
    if (rowCount() > 0) emit dataChanged(index(0, 0), index(rowCount() - 1, ColumnCount - 1));
  });
  reset();
}

void ViewsModel::reset() {
  beginResetModel();
  visible_.assign(std::size_t(s_->viewCount()), 1);
  endResetModel();  // new views are all visible; whoever shows them redraws for the new views anyway
}

int ViewsModel::rowCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : s_->viewCount();
}
int ViewsModel::columnCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : ColumnCount;
}

QColor ViewsModel::paletteColor(int k) {
  static const QColor palette[] = {
      QColor(31, 119, 180), QColor(255, 127, 14),  QColor(44, 160, 44),   QColor(214, 39, 40),  QColor(148, 103, 189),
      QColor(140, 86, 75),  QColor(227, 119, 194), QColor(127, 127, 127), QColor(188, 189, 34), QColor(23, 190, 207)};
  return palette[std::size_t(k) % (sizeof palette / sizeof palette[0])];
}

bool ViewsModel::visible(int view) const {
  return view >= 0 && std::size_t(view) < visible_.size() && visible_[std::size_t(view)];
}
QColor ViewsModel::color(int view) const {
  return paletteColor(view);
}

QVariant ViewsModel::data(const QModelIndex& index, int role) const {
  if (!index.isValid() || index.row() >= rowCount()) return {};
  const int k = index.row();
  const AuthorResult& r = s_->result();
  const bool reg = s_->shownStage() >= Stage::Registered && std::size_t(k) < r.registration.views.size();
  const ViewRegistration* v = reg ? &r.registration.views[std::size_t(k)] : nullptr;
  if (role == Qt::CheckStateRole && index.column() == Name) return visible(k) ? Qt::Checked : Qt::Unchecked;
  if (role == Qt::DecorationRole && index.column() == Name) return color(k);
  if (role == Qt::ToolTipRole) {
    QString tip = s_->viewPaths().value(k);
    if (reg && std::size_t(k) < r.views.size()) {
      tip += QLatin1Char('\n') + QString::fromStdString(r.views[std::size_t(k)].level.summary);
      tip += QLatin1Char('\n') + QString::fromStdString(r.views[std::size_t(k)].has_object
                                                            ? r.views[std::size_t(k)].segment.summary
                                                            : r.views[std::size_t(k)].problem);
      if (v && !v->reason.empty()) tip += QLatin1Char('\n') + QString::fromStdString(v->reason);
    }
    return tip;
  }
  if (role == Qt::ForegroundRole && index.column() == Verdict && v)
    return v->verdict == ViewVerdict::Accepted ? QColor(30, 130, 30) : QColor(190, 30, 30);
  if (role == Qt::TextAlignmentRole && index.column() != Name && index.column() != Verdict)
    return int(Qt::AlignRight | Qt::AlignVCenter);
  if (role != Qt::DisplayRole) return {};
  switch (index.column()) {
    case Name: return QFileInfo(s_->viewPaths().value(k)).fileName();
    case Points: return qulonglong(s_->rawViews()[std::size_t(k)].size());
    case Object:
      return reg && std::size_t(k) < r.views.size()
                 ? QVariant(qulonglong(r.views[std::size_t(k)].segment.object.size()))
                 : QVariant();
    case Fitness: return v ? QVariant(num(100.0 * v->fitness, 1) + QStringLiteral(" %")) : QVariant();
    case Rmse: return v ? QVariant(num(1000.0 * v->rmse, 1) + QStringLiteral(" mm")) : QVariant();
    case Correction:
      return v ? QVariant(QStringLiteral("%1 mm, %2°")
                              .arg(num(1000.0 * v->correction_translation, 1), num(v->correction_rotation_deg, 2)))
               : QVariant();
    case Verdict:
      if (!v) return {};
      if (v->verdict == ViewVerdict::Accepted) return v->anchor ? tr("anchor") : tr("accepted");
      return tr("rejected: %1").arg(QString::fromStdString(v->reason));
    default: return {};
  }
}

bool ViewsModel::setData(const QModelIndex& index, const QVariant& value, int role) {
  if (!index.isValid() || index.column() != Name || role != Qt::CheckStateRole) return false;
  visible_[std::size_t(index.row())] = value.toInt() == Qt::Checked;
  emit dataChanged(index, index, {Qt::CheckStateRole});
  emit visibilityChanged();
  return true;
}

QVariant ViewsModel::headerData(int section, Qt::Orientation o, int role) const {
  if (o != Qt::Horizontal || role != Qt::DisplayRole) return {};
  static const char* names[] = {"View", "Points", "Object", "Fitness", "RMSE", "Correction", "Verdict"};
  return section >= 0 && section < ColumnCount ? tr(names[section]) : QVariant();
}

Qt::ItemFlags ViewsModel::flags(const QModelIndex& index) const {
  if (!index.isValid()) return Qt::NoItemFlags;
  Qt::ItemFlags f = Qt::ItemIsEnabled | Qt::ItemIsSelectable;
  if (index.column() == Name) f |= Qt::ItemIsUserCheckable;
  return f;
}

// ---------------------------------------------------------------------------------------------
ComponentsModel::ComponentsModel(AuthorSession* session, QObject* parent) : QAbstractTableModel(parent), s_(session) {
  // The graph is replaced as a whole on every edit (undo/redo included): reset.
  connect(s_, &AuthorSession::graphChanged, this, [this] {
    beginResetModel();
    endResetModel();
  });
}

int ComponentsModel::rowCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : int(s_->graph().nodes.size());
}
int ComponentsModel::columnCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : ColumnCount;
}

QVariant ComponentsModel::data(const QModelIndex& index, int role) const {
  if (!index.isValid() || index.row() >= rowCount()) return {};
  const FurnitureGraph& g = s_->graph();
  const Node& n = g.nodes[std::size_t(index.row())];
  if (role == Qt::DecorationRole && index.column() == Type) return typeColor(n.type);
  if (role == Qt::FontRole && n.main) {
    QFont f;
    f.setBold(true);
    return f;
  }
  if (role == Qt::ToolTipRole && index.column() == Id && n.main) return tr("the main node");
  if (role == Qt::TextAlignmentRole && index.column() != Label && index.column() != Type)
    return int(Qt::AlignRight | Qt::AlignVCenter);
  if (role == Qt::UserRole) return n.id;
  const bool edit = role == Qt::EditRole;
  if (role != Qt::DisplayRole && !edit) return {};
  switch (index.column()) {
    case Id: return n.main ? QStringLiteral("%1 ★").arg(n.id) : QString::number(n.id);
    case Label: return QString::fromStdString(n.label);
    case Type: return typeName(n.type);
    case Height: return edit ? QVariant(double(n.features.height)) : QVariant(num(n.features.height, 3));
    case HeightStd: return edit ? QVariant(double(n.features.height_std)) : QVariant(num(n.features.height_std, 3));
    case Area: return edit ? QVariant(double(n.features.area)) : QVariant(num(n.features.area, 3));
    case Center: return vec(n.center, 2);
    case Eigenvalues:
      return QStringLiteral("%1, %2, %3")
          .arg(n.eigenvalues.x(), 0, 'g', 3)
          .arg(n.eigenvalues.y(), 0, 'g', 3)
          .arg(n.eigenvalues.z(), 0, 'g', 3);
    case Points: return qulonglong(n.points);
    case Weight: {
      const std::size_t k = std::size_t(index.row());
      return k < g.weights.size() ? QVariant(num(100.0 * double(g.weights[k]), 1) + QStringLiteral(" %")) : QVariant();
    }
    case EpsHeight: return edit ? QVariant(double(n.uncertainty.height)) : QVariant(num(n.uncertainty.height, 3));
    case EpsStd: return edit ? QVariant(double(n.uncertainty.height_std)) : QVariant(num(n.uncertainty.height_std, 3));
    case EpsArea: return edit ? QVariant(double(n.uncertainty.area)) : QVariant(num(n.uncertainty.area, 3));
    default: return {};
  }
}

bool ComponentsModel::setData(const QModelIndex& index, const QVariant& value, int role) {
  if (!index.isValid() || role != Qt::EditRole || index.row() >= rowCount()) return false;
  const Node n = s_->graph().nodes[std::size_t(index.row())];
  const int id = n.id;
  QString err;
  bool ok = true;
  switch (index.column()) {
    case Label: {
      const std::string label = value.toString().toStdString();
      if (label == n.label) return false;
      err = s_->edit(tr("Rename node %1").arg(id), [&](FurnitureGraph& g) { setNodeLabel(g, id, label); });
      break;
    }
    case Type: {
      ComponentType t;
      if (!parseComponentType(value.toString().toLower().toStdString(), t)) {
        err = tr("'%1' is no component type (horizontal, vertical, leg)").arg(value.toString());
        break;
      }
      if (t == n.type) return false;
      err = s_->edit(tr("Node %1 becomes %2").arg(id).arg(typeName(t)),
                     [&](FurnitureGraph& g) { setNodeType(g, id, t); });
      break;
    }
    case EpsHeight:
    case EpsStd:
    case EpsArea: {
      const double v = value.toDouble(&ok);
      if (!ok) {
        err = tr("'%1' is not a number").arg(value.toString());
        break;
      }
      Features e = n.uncertainty;
      (index.column() == EpsHeight ? e.height : index.column() == EpsStd ? e.height_std : e.area) = float(v);
      err = s_->edit(tr("Uncertainty of node %1").arg(id), [&](FurnitureGraph& g) { setUncertainty(g, id, e); });
      break;
    }
    default: return false;
  }
  error_ = err;
  if (!err.isEmpty()) {
    emit editRefused(err);
    return false;
  }
  return true;
}

QVariant ComponentsModel::headerData(int section, Qt::Orientation o, int role) const {
  if (o != Qt::Horizontal) return {};
  static const char* names[] = {"Id",         "Label",           "Type",   "Height [m]", "Height std [m]", "Area [m²]",
                                "Centre [m]", "PCA eigenvalues", "Points", "Weight",     "ε height [m]",   "ε std [m]",
                                "ε area [m²]"};
  static const char* tips[] = {"node id (★: the main node)",
                               "a name for the part",
                               "horizontal, vertical or leg",
                               "mean z of its points (§5.1.1)",
                               "standard deviation of z",
                               "occupied area",
                               "mean point",
                               "of its points, ascending",
                               "points in the merged cloud",
                               "its share of the whole graph's area (§5.3.3)",
                               "uncertainty of height (§5.3.2)",
                               "uncertainty of height std",
                               "uncertainty of area"};
  if (section < 0 || section >= ColumnCount) return {};
  if (role == Qt::DisplayRole) return tr(names[section]);
  if (role == Qt::ToolTipRole) return tr(tips[section]);
  return {};
}

Qt::ItemFlags ComponentsModel::flags(const QModelIndex& index) const {
  if (!index.isValid()) return Qt::NoItemFlags;
  Qt::ItemFlags f = Qt::ItemIsEnabled | Qt::ItemIsSelectable;
  const int c = index.column();
  if (c == Label || c == Type || c == EpsHeight || c == EpsStd || c == EpsArea) f |= Qt::ItemIsEditable;
  return f;
}

// ---------------------------------------------------------------------------------------------
SubgraphModel::SubgraphModel(AuthorSession* session, QObject* parent) : QAbstractTableModel(parent), s_(session) {
  connect(s_, &AuthorSession::graphChanged, this, &SubgraphModel::rebuild);
  rebuild();
}

void SubgraphModel::rebuild() {
  beginResetModel();
  rows_.clear();
  const FurnitureGraph& g = s_->graph();
  for (std::size_t k = 0; k < g.nodes.size() && k < g.weights.size(); ++k)
    rows_.push_back({-1, g.nodes[k].id, g.weights[k]});
  for (std::size_t s = 0; s < g.subgraphs.size(); ++s)
    for (std::size_t k = 0; k < g.subgraphs[s].nodes.size() && k < g.subgraphs[s].weights.size(); ++k)
      rows_.push_back({int(s), g.subgraphs[s].nodes[k], g.subgraphs[s].weights[k]});
  endResetModel();
}

int SubgraphModel::rowCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : int(rows_.size());
}
int SubgraphModel::columnCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : ColumnCount;
}

QVariant SubgraphModel::data(const QModelIndex& index, int role) const {
  if (!index.isValid() || std::size_t(index.row()) >= rows_.size()) return {};
  const Row& r = rows_[std::size_t(index.row())];
  const FurnitureGraph& g = s_->graph();
  const fg::Node* n = g.node(r.node);
  if (role == Qt::DecorationRole && index.column() == Type && n) return typeColor(n->type);
  if (role == Qt::EditRole && index.column() == Weight) return 100.0 * double(r.weight);
  if (role != Qt::DisplayRole) return {};
  switch (index.column()) {
    case Subgraph:
      return r.subgraph < 0 ? tr("whole graph") : QString::fromStdString(g.subgraphs[std::size_t(r.subgraph)].name());
    case Node: return r.node;
    case Label: return n ? QString::fromStdString(n->label) : QString();
    case Type: return n ? typeName(n->type) : QString();
    case Weight: return num(100.0 * double(r.weight), 2) + QStringLiteral(" %");
    default: return {};
  }
}

bool SubgraphModel::setData(const QModelIndex& index, const QVariant& value, int role) {
  if (!index.isValid() || index.column() != Weight || role != Qt::EditRole) return false;
  const Row r = rows_[std::size_t(index.row())];
  bool ok = false;
  const double pct = value.toDouble(&ok);
  if (!ok) return false;
  return s_
      ->edit(tr("Weight of node %1").arg(r.node),
             [&](FurnitureGraph& g) { setNodeWeight(g, r.subgraph, r.node, float(pct / 100.0)); })
      .isEmpty();
}

QVariant SubgraphModel::headerData(int section, Qt::Orientation o, int role) const {
  if (o != Qt::Horizontal || role != Qt::DisplayRole) return {};
  static const char* names[] = {"Subgraph", "Node", "Label", "Type", "Weight"};
  return section >= 0 && section < ColumnCount ? tr(names[section]) : QVariant();
}

Qt::ItemFlags SubgraphModel::flags(const QModelIndex& index) const {
  if (!index.isValid()) return Qt::NoItemFlags;
  Qt::ItemFlags f = Qt::ItemIsEnabled | Qt::ItemIsSelectable;
  if (index.column() == Weight) f |= Qt::ItemIsEditable;
  return f;
}

// ---------------------------------------------------------------------------------------------
FeatureWeightsModel::FeatureWeightsModel(AuthorSession* session, QObject* parent)
    : QAbstractTableModel(parent), s_(session) {
  connect(s_, &AuthorSession::graphChanged, this, [this] { emit dataChanged(index(0, 0), index(2, 2)); });
}

int FeatureWeightsModel::rowCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : 3;
}
int FeatureWeightsModel::columnCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : 3;
}

QVariant FeatureWeightsModel::data(const QModelIndex& index, int role) const {
  if (!index.isValid()) return {};
  const FeatureWeights& w = s_->graph().feature_weights[std::size_t(index.row())];
  const float v = index.column() == 0 ? w.height : index.column() == 1 ? w.height_std : w.area;
  if (role == Qt::EditRole) return double(v);
  if (role == Qt::DisplayRole) return num(v, 2);
  if (role == Qt::TextAlignmentRole) return int(Qt::AlignRight | Qt::AlignVCenter);
  return {};
}

bool FeatureWeightsModel::setData(const QModelIndex& index, const QVariant& value, int role) {
  if (!index.isValid() || role != Qt::EditRole) return false;
  bool ok = false;
  const double v = value.toDouble(&ok);
  if (!ok) return false;
  const ComponentType t = ComponentType(index.row());
  FeatureWeights w = s_->graph().feature_weights[std::size_t(index.row())];
  (index.column() == 0 ? w.height : index.column() == 1 ? w.height_std : w.area) = float(v);
  return s_->edit(tr("Feature weights of %1").arg(typeName(t)), [&](FurnitureGraph& g) { setFeatureWeights(g, t, w); })
      .isEmpty();
}

QVariant FeatureWeightsModel::headerData(int section, Qt::Orientation o, int role) const {
  if (role != Qt::DisplayRole) return {};
  if (o == Qt::Horizontal) {
    static const char* names[] = {"height", "height std", "area"};
    return section >= 0 && section < 3 ? tr(names[section]) : QVariant();
  }
  return section >= 0 && section < 3 ? typeName(ComponentType(section)) : QVariant();
}

Qt::ItemFlags FeatureWeightsModel::flags(const QModelIndex& index) const {
  if (!index.isValid()) return Qt::NoItemFlags;
  return Qt::ItemIsEnabled | Qt::ItemIsSelectable | Qt::ItemIsEditable;
}

}  // namespace fg::ui
