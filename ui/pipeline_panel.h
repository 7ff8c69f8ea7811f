// PipelinePanel: the authoring pipeline's parameters and runs (issue 7). The fields come from
// core's parameter descriptions (name, unit, default, range, help as tooltip), one section per
// stage; Run buttons per stage and Run all; a progress bar and a working Cancel. A changed
// parameter marks its stage and the later ones stale; running re-uses what does not depend on it.
#pragma once

#include <QWidget>

#include "session.h"

class QGridLayout;
class QLabel;
class QProgressBar;
class QPushButton;
class QToolBox;

namespace fg::ui {

class PipelinePanel : public QWidget {
  Q_OBJECT
 public:
  explicit PipelinePanel(AuthorSession* session, QWidget* parent = nullptr);
  /// The editor widget of a parameter (tests): a QDoubleSpinBox, QSpinBox, QCheckBox or QComboBox.
  QWidget* field(ParamGroup g, const std::string& name) const;
  QPushButton* runAllButton() const { return run_all_; }
  QPushButton* cancelButton() const { return cancel_; }

 signals:
  /// Asks the window to run up to `target` (it may first ask the user about unsaved edits).
  void runRequested(fg::ui::Stage target);

 private:
  /// The editor of one parameter, wired to set().
  QWidget* makeField(ParamGroup g, const ParamSpec& spec);
  /// Sets a parameter from its field; a refusal (a run in progress) is shown and the field reset.
  void set(ParamGroup g, const std::string& name, double value);
  QGridLayout* makeRunButtons();
  /// Follows the session's runs (progress bar, state line) and parameter changes.
  void followSession();
  void updateState();
  void loadValues();

  AuthorSession* s_;
  QToolBox* groups_;
  std::vector<std::tuple<ParamGroup, std::string, QWidget*>> fields_;
  QPushButton *run_register_, *run_extract_, *run_graph_, *run_all_, *cancel_, *reset_;
  QProgressBar* bar_;
  QLabel* state_;
  bool loading_ = false;
};

}  // namespace fg::ui
