// The detection inspector's item models (issue 8) over one scene's DetectionResult: the
// detections, Table 6.1 (scene graphs × models, main-node similarity, candidates marked) and
// Table 6.2 for one scene graph and one model (every subgraph, node by node). Tested without a
// window against `furnigraph-cli detect --json` for the same scene.
#pragma once

#include <QAbstractTableModel>
#include <vector>

#include "furnigraph/detect.h"
#include "furnigraph/evaluate.h"

namespace fg::ui {

/// What the inspector holds for the scene shown: the result, the library, and the ground truth's
/// judgement when the scene has one.
struct InspectedScene {
  const DetectionResult* result = nullptr;
  const ModelLibrary* library = nullptr;
  const SceneJudgement* judgement = nullptr;  ///< null without ground truth
  const SceneTruth* truth = nullptr;
  const DetectionParams* params = nullptr;  ///< the detection's parameters (null: the defaults)
};

/// What the rules that fired on a subgraph did (empty when none did): "ruled out: why", or, when
/// verification made them costs below a veto (DetectionParams::ruleCost < 1), "costs 0.05: why".
QString subgraphVerdict(const SubgraphScore& s, const DetectionParams* params);
/// Rules fired on the subgraph, and verification made them a cost below a veto.
bool subgraphCosted(const SubgraphScore& s, const DetectionParams* params);

class DetectionsModel : public QAbstractTableModel {
  Q_OBJECT
 public:
  enum Column { Class, Model, Score, Subgraph, Center, Size, Judged, ColumnCount };
  explicit DetectionsModel(QObject* parent = nullptr) : QAbstractTableModel(parent) {}
  void setScene(const InspectedScene& s);
  int rowCount(const QModelIndex& parent = {}) const override;
  int columnCount(const QModelIndex& parent = {}) const override;
  QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
  QVariant headerData(int section, Qt::Orientation o, int role = Qt::DisplayRole) const override;

 private:
  InspectedScene s_;
};

/// Table 6.1: one row per scene graph (its main H component), one column per model; the cell is
/// the main-node similarity, candidates (>= the candidate threshold) bold on green; the tooltip
/// has the three feature terms.
class SimilarityModel : public QAbstractTableModel {
  Q_OBJECT
 public:
  explicit SimilarityModel(QObject* parent = nullptr) : QAbstractTableModel(parent) {}
  void setScene(const InspectedScene& s);
  int rowCount(const QModelIndex& parent = {}) const override;
  int columnCount(const QModelIndex& parent = {}) const override;
  QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
  QVariant headerData(int section, Qt::Orientation o, int role = Qt::DisplayRole) const override;

 private:
  InspectedScene s_;
};

/// Table 6.2 for one (scene graph, model): a row per (subgraph, model node) with the scene component
/// assigned to it, its weight and similarity, and per subgraph its score or why it is ruled out.
class ComparisonModel : public QAbstractTableModel {
  Q_OBJECT
 public:
  enum Column { Subgraph, Score, Node, Component, Weight, Similarity, Note, ColumnCount };
  explicit ComparisonModel(QObject* parent = nullptr) : QAbstractTableModel(parent) {}
  void setScene(const InspectedScene& s);
  /// Which comparison to show; -1 clears.
  void select(int graph, int model);
  int graph() const { return graph_; }
  int model() const { return model_; }
  int rowCount(const QModelIndex& parent = {}) const override;
  int columnCount(const QModelIndex& parent = {}) const override;
  QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
  QVariant headerData(int section, Qt::Orientation o, int role = Qt::DisplayRole) const override;

 private:
  struct Row {
    int subgraph;  ///< index into ModelComparison::subgraphs
    int node;      ///< index into its nodes, -1: the subgraph's summary row
  };
  void rebuild();
  const ModelComparison* comparison() const;
  InspectedScene s_;
  int graph_ = -1, model_ = -1;
  std::vector<Row> rows_;
};

QString verdictText(Verdict v);

}  // namespace fg::ui
