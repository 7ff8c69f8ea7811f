#include "pipeline_panel.h"

#include <cmath>

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGridLayout>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QScrollArea>
#include <QSpinBox>
#include <QToolBox>
#include <QVBoxLayout>

#include "furnigraph/error.h"

namespace fg::ui {
namespace {

constexpr ParamGroup kGroups[] = {ParamGroup::Level,      ParamGroup::Segment, ParamGroup::Registration,
                                  ParamGroup::Extraction, ParamGroup::Graph,   ParamGroup::Author};

/// The decimals a value needs to be shown exactly (0.005 -> 3, 1e-6 -> 6), at most `cap`.
int decimalsOf(double v, int cap) {
  v = std::abs(v);
  int d = 0;
  while (d < cap && std::abs(v * std::pow(10.0, d) - std::round(v * std::pow(10.0, d))) >
                        1e-6 * std::max(1.0, v * std::pow(10.0, d)))
    ++d;
  return d;
}

int decimalsFor(const ParamSpec& s) {
  // Enough for the default and both ends of the range, so that every value of the range can be
  // typed and the range's ends are shown as they are (icp-voxel's 0.002 needs 3: with 2 the
  // field's least value would read, and be, 0.00). At least 2; at most 10 (a 1e-9 guard).
  int d = 2;
  for (double v : {s.default_value, s.min_value, s.max_value})
    if (std::isfinite(v)) d = std::max(d, decimalsOf(v, 10));
  return d;
}

double stepFor(const ParamSpec& s, int decimals) {
  // A tenth of the default's order of magnitude (0.05 m -> 0.01 m), or of the range's small end
  // when the default is 0; never finer than the last decimal shown.
  double ref = std::abs(s.default_value);
  if (ref == 0) ref = std::max(std::abs(s.min_value), std::abs(s.max_value) / 100.0);
  const double step = ref > 0 ? std::pow(10.0, std::floor(std::log10(ref))) / 10.0 : 0.1;
  return std::max(step, std::pow(10.0, -decimals));
}

/// The field's tooltip: flag, unit, help, and the default of authoring (`def`: AuthorParams' own,
/// which may differ from the stage's, e.g. levelling forced) with the range or the choices.
QString paramTip(const ParamSpec& spec, double def) {
  const QString unit = spec.unit.empty() ? QString() : QStringLiteral(" ") + QString::fromStdString(spec.unit);
  QString tip = QStringLiteral("<b>--%1</b>%2<br>%3<br>")
                    .arg(QString::fromStdString(spec.name),
                         spec.unit.empty() ? QString() : QStringLiteral(" [%1]").arg(QString::fromStdString(spec.unit)),
                         QString::fromStdString(spec.help).toHtmlEscaped());
  switch (spec.kind) {
    case ParamSpec::Kind::Choice: {
      QStringList names;
      for (const std::string& c : spec.choices) names << QString::fromStdString(c);
      const int i = int(std::lround(def));
      tip += QStringLiteral("choices: %1; default %2")
                 .arg(names.join(QStringLiteral(", ")), i >= 0 && i < names.size() ? names[i] : QString::number(def));
      break;
    }
    case ParamSpec::Kind::Bool:
      tip += QStringLiteral("default %1").arg(def != 0 ? QStringLiteral("on") : QStringLiteral("off"));
      break;
    default: {
      const int d = spec.kind == ParamSpec::Kind::Real ? decimalsFor(spec) : 0;
      auto num = [d](double v) { return QString::number(v, 'f', d); };
      tip += QStringLiteral("default %1%4, range [%2, %3]%4")
                 .arg(num(def), num(spec.min_value), num(spec.max_value), unit);
    }
  }
  return tip;
}

}  // namespace

PipelinePanel::PipelinePanel(AuthorSession* session, QWidget* parent) : QWidget(parent), s_(session) {
  auto* layout = new QVBoxLayout(this);
  groups_ = new QToolBox(this);
  AuthorParams defaults;  // what "Defaults" restores and a field is bold against
  for (ParamGroup g : kGroups) {
    auto* page = new QWidget;
    auto* form = new QFormLayout(page);
    form->setFieldGrowthPolicy(QFormLayout::AllNonFixedFieldsGrow);
    for (const ParamSpec& spec : paramSpecs(g)) {
      const QString tip = paramTip(spec, spec.get(paramsOf(defaults, g)));
      QWidget* w = makeField(g, spec);
      w->setToolTip(tip);
      w->setObjectName(QString::fromStdString(spec.name));
      auto* label = new QLabel(QString::fromStdString(spec.name));
      label->setToolTip(tip);
      form->addRow(label, w);
      fields_.emplace_back(g, spec.name, w);
    }
    auto* scroll = new QScrollArea;
    scroll->setWidget(page);
    scroll->setWidgetResizable(true);
    scroll->setFrameShape(QFrame::NoFrame);
    groups_->addItem(scroll, paramGroupName(g));
  }
  layout->addWidget(groups_, 1);
  layout->addLayout(makeRunButtons());
  bar_ = new QProgressBar;
  bar_->setRange(0, 1000);
  bar_->setTextVisible(true);
  layout->addWidget(bar_);
  state_ = new QLabel;
  state_->setWordWrap(true);
  layout->addWidget(state_);
  followSession();
  loadValues();
  updateState();
}

QWidget* PipelinePanel::makeField(ParamGroup g, const ParamSpec& spec) {
  const std::string name = spec.name;
  switch (spec.kind) {
    case ParamSpec::Kind::Real: {
      auto* box = new QDoubleSpinBox;
      box->setDecimals(decimalsFor(spec));  // before the range: setDecimals rounds it
      box->setRange(spec.min_value, spec.max_value);
      box->setSingleStep(stepFor(spec, box->decimals()));
      if (!spec.unit.empty()) box->setSuffix(QStringLiteral(" ") + QString::fromStdString(spec.unit));
      box->setKeyboardTracking(false);
      connect(box, qOverload<double>(&QDoubleSpinBox::valueChanged), this,
              [this, g, name](double v) { set(g, name, v); });
      return box;
    }
    case ParamSpec::Kind::Integer: {
      auto* box = new QSpinBox;
      box->setRange(int(std::max(-2e9, spec.min_value)), int(std::min(2e9, spec.max_value)));
      if (!spec.unit.empty()) box->setSuffix(QStringLiteral(" ") + QString::fromStdString(spec.unit));
      box->setKeyboardTracking(false);
      connect(box, qOverload<int>(&QSpinBox::valueChanged), this, [this, g, name](int v) { set(g, name, v); });
      return box;
    }
    case ParamSpec::Kind::Bool: {
      auto* box = new QCheckBox;
      connect(box, &QCheckBox::toggled, this, [this, g, name](bool v) { set(g, name, v ? 1 : 0); });
      return box;
    }
    case ParamSpec::Kind::Choice: {
      auto* box = new QComboBox;
      for (const std::string& c : spec.choices) box->addItem(QString::fromStdString(c));
      connect(box, qOverload<int>(&QComboBox::currentIndexChanged), this, [this, g, name](int v) { set(g, name, v); });
      return box;
    }
  }
  return new QWidget;
}

void PipelinePanel::set(ParamGroup g, const std::string& name, double value) {
  if (loading_) return;
  try {
    s_->setParam(g, name, value);
  } catch (const InputError& e) {  // refused (a run in progress): the field shows the value kept
    state_->setText(QString::fromStdString(e.what()));
    loadValues();
  }
}

QGridLayout* PipelinePanel::makeRunButtons() {
  auto* runs = new QGridLayout;
  run_register_ = new QPushButton(tr("1 Register views"));
  run_register_->setToolTip(tr("Level every view, segment the object, register the views with ICP and merge them"));
  run_extract_ = new QPushButton(tr("2 Extract components"));
  run_extract_->setToolTip(tr("The height-histogram extraction on the merged cloud (chapter 4)"));
  run_graph_ = new QPushButton(tr("3 Build graph"));
  run_graph_->setToolTip(tr("Nodes, edges, opposite pairs, subgraphs, weights and uncertainties (§5.2–5.3)"));
  run_all_ = new QPushButton(tr("Run all"));
  run_all_->setDefault(true);
  run_all_->setShortcut(QKeySequence(Qt::CTRL | Qt::Key_R));
  run_all_->setToolTip(tr("Run every stale stage (Ctrl+R)"));
  cancel_ = new QPushButton(tr("Cancel"));
  cancel_->setShortcut(QKeySequence(Qt::Key_Escape));
  reset_ = new QPushButton(tr("Defaults"));
  reset_->setToolTip(tr("Every parameter back to its default"));
  runs->addWidget(run_register_, 0, 0);
  runs->addWidget(run_extract_, 0, 1);
  runs->addWidget(run_graph_, 1, 0);
  runs->addWidget(run_all_, 1, 1);
  runs->addWidget(reset_, 2, 0);
  runs->addWidget(cancel_, 2, 1);
  connect(run_register_, &QPushButton::clicked, this, [this] { emit runRequested(Stage::Registered); });
  connect(run_extract_, &QPushButton::clicked, this, [this] { emit runRequested(Stage::Extracted); });
  connect(run_graph_, &QPushButton::clicked, this, [this] { emit runRequested(Stage::Graphed); });
  connect(run_all_, &QPushButton::clicked, this, [this] { emit runRequested(Stage::Graphed); });
  connect(cancel_, &QPushButton::clicked, s_, &AuthorSession::cancel);
  connect(reset_, &QPushButton::clicked, this, [this] {
    try {
      s_->setParams(AuthorParams{});
    } catch (const InputError& e) {
      state_->setText(QString::fromStdString(e.what()));
    }
  });
  return runs;
}

void PipelinePanel::followSession() {
  connect(s_, &AuthorSession::progress, this, [this](double f, const QString& stage) {
    bar_->setValue(int(1000 * f));
    bar_->setFormat(QStringLiteral("%1 — %p%").arg(stage));
    updateState();
  });
  for (auto sig : {&AuthorSession::stageChanged, &AuthorSession::viewsChanged})
    connect(s_, sig, this, &PipelinePanel::updateState);
  connect(s_, &AuthorSession::finished, this, [this] {
    bar_->setValue(1000);
    bar_->setFormat(tr("done in %1 s").arg(s_->lastRunMs() / 1000.0, 0, 'f', 1));
    updateState();
  });
  connect(s_, &AuthorSession::failed, this, [this](const QString& m) {
    bar_->setValue(0);
    bar_->setFormat(tr("failed"));
    state_->setText(m);
    updateState();
  });
  connect(s_, &AuthorSession::cancelled, this, [this] {
    bar_->setValue(0);
    bar_->setFormat(tr("cancelled: nothing changed"));
    updateState();
  });
  connect(s_, &AuthorSession::paramsChanged, this, &PipelinePanel::loadValues);
}

QWidget* PipelinePanel::field(ParamGroup g, const std::string& name) const {
  for (const auto& [fg, n, w] : fields_)
    if (fg == g && n == name) return w;
  return nullptr;
}

void PipelinePanel::loadValues() {
  loading_ = true;
  AuthorParams p = s_->params(), defaults;
  for (const auto& [g, name, w] : fields_) {
    for (const ParamSpec& spec : paramSpecs(g)) {
      if (spec.name != name) continue;
      const double v = spec.get(paramsOf(p, g));
      const bool changed = std::abs(v - spec.get(paramsOf(defaults, g))) > 1e-9;
      if (auto* d = qobject_cast<QDoubleSpinBox*>(w))
        d->setValue(v);
      else if (auto* i = qobject_cast<QSpinBox*>(w))
        i->setValue(int(std::lround(v)));
      else if (auto* c = qobject_cast<QCheckBox*>(w))
        c->setChecked(v != 0);
      else if (auto* b = qobject_cast<QComboBox*>(w))
        b->setCurrentIndex(int(v));
      QFont f = w->font();
      f.setBold(changed);  // changed from the default: bold
      w->setFont(f);
    }
  }
  loading_ = false;
}

void PipelinePanel::updateState() {
  const bool busy = s_->busy(), views = s_->viewCount() > 0;
  const Stage st = s_->stage();
  run_register_->setEnabled(!busy && views);
  run_extract_->setEnabled(!busy && views);
  run_graph_->setEnabled(!busy && views);
  run_all_->setEnabled(!busy && views && st < Stage::Graphed);
  cancel_->setEnabled(busy);
  reset_->setEnabled(!busy);
  groups_->setEnabled(!busy);
  if (!busy) {
    QString text = tr("State: %1").arg(stageName(st));
    if (s_->shownStage() > st) text += tr(" (results after that are stale: a parameter changed)");
    state_->setText(text);
  } else {
    state_->setText(tr("Running…"));
  }
}

}  // namespace fg::ui
