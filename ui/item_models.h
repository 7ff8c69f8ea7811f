// The workbench's Qt item models over AuthorSession (issue 7): they live apart from the widgets and
// are tested without a window (tests/ui/test_workbench.cpp, QAbstractItemModelTester). Edits go
// through AuthorSession::edit, so every change is undoable.
#pragma once

#include <QAbstractTableModel>
#include <QColor>
#include <vector>

#include "session.h"

namespace fg::ui {

/// The loaded partial views: name, points, visibility (checkable), colour, and after registration
/// fitness, RMSE, correction and verdict (a rejected view's reason as tooltip).
class ViewsModel : public QAbstractTableModel {
  Q_OBJECT
 public:
  enum Column { Name, Points, Object, Fitness, Rmse, Correction, Verdict, ColumnCount };
  explicit ViewsModel(AuthorSession* session, QObject* parent = nullptr);
  int rowCount(const QModelIndex& parent = {}) const override;
  int columnCount(const QModelIndex& parent = {}) const override;
  QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
  bool setData(const QModelIndex& index, const QVariant& value, int role = Qt::EditRole) override;
  QVariant headerData(int section, Qt::Orientation o, int role = Qt::DisplayRole) const override;
  Qt::ItemFlags flags(const QModelIndex& index) const override;

  bool visible(int view) const;
  QColor color(int view) const;
  /// The colour of view k in the per-view colouring (a qualitative palette).
  static QColor paletteColor(int k);

 signals:
  void visibilityChanged();

 private:
  void reset();
  AuthorSession* s_;
  std::vector<char> visible_;
};

/// The model graph's nodes (the model's components): id, label, type, height, height_std, area,
/// centre, PCA eigenvalues, points, weight and the three uncertainties. Label, type and the
/// uncertainties are editable (undoable through the session).
class ComponentsModel : public QAbstractTableModel {
  Q_OBJECT
 public:
  enum Column {
    Id,
    Label,
    Type,
    Height,
    HeightStd,
    Area,
    Center,
    Eigenvalues,
    Points,
    Weight,
    EpsHeight,
    EpsStd,
    EpsArea,
    ColumnCount
  };
  explicit ComponentsModel(AuthorSession* session, QObject* parent = nullptr);
  int rowCount(const QModelIndex& parent = {}) const override;
  int columnCount(const QModelIndex& parent = {}) const override;
  QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
  bool setData(const QModelIndex& index, const QVariant& value, int role = Qt::EditRole) override;
  QVariant headerData(int section, Qt::Orientation o, int role = Qt::DisplayRole) const override;
  Qt::ItemFlags flags(const QModelIndex& index) const override;
  /// The last refused edit's message ("" if none): the view shows it.
  QString lastError() const { return error_; }

 signals:
  void editRefused(const QString& message);

 private:
  AuthorSession* s_;
  QString error_;
};

/// The quadrant subgraphs with their node weights (Table 5.2 as a view), and the whole graph's:
/// one row per (subgraph, node). The weight (in %) is editable.
class SubgraphModel : public QAbstractTableModel {
  Q_OBJECT
 public:
  enum Column { Subgraph, Node, Label, Type, Weight, ColumnCount };
  explicit SubgraphModel(AuthorSession* session, QObject* parent = nullptr);
  int rowCount(const QModelIndex& parent = {}) const override;
  int columnCount(const QModelIndex& parent = {}) const override;
  QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
  bool setData(const QModelIndex& index, const QVariant& value, int role = Qt::EditRole) override;
  QVariant headerData(int section, Qt::Orientation o, int role = Qt::DisplayRole) const override;
  Qt::ItemFlags flags(const QModelIndex& index) const override;

 private:
  struct Row {
    int subgraph;  ///< -1: the whole graph
    int node;
    float weight;
  };
  void rebuild();
  AuthorSession* s_;
  std::vector<Row> rows_;
};

/// Table 5.1: the feature weights per component type (rows H, V, L; columns height, height_std,
/// area), editable.
class FeatureWeightsModel : public QAbstractTableModel {
  Q_OBJECT
 public:
  explicit FeatureWeightsModel(AuthorSession* session, QObject* parent = nullptr);
  int rowCount(const QModelIndex& parent = {}) const override;
  int columnCount(const QModelIndex& parent = {}) const override;
  QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
  bool setData(const QModelIndex& index, const QVariant& value, int role = Qt::EditRole) override;
  QVariant headerData(int section, Qt::Orientation o, int role = Qt::DisplayRole) const override;
  Qt::ItemFlags flags(const QModelIndex& index) const override;

 private:
  AuthorSession* s_;
};

/// The colour of a component type as in the thesis' figures: horizontal yellow, vertical green, legs red.
QColor typeColor(ComponentType t);
QString typeName(ComponentType t);

}  // namespace fg::ui
