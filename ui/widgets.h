// Small widget helpers shared by the workbench and the inspector.
#pragma once

#include <cstdint>

#include <QColor>
#include <QDockWidget>
#include <QHeaderView>
#include <QMainWindow>
#include <QTableView>

namespace fg::ui {

/// A table over `model`: row selection, alternating rows, compact rows, last column stretched.
inline QTableView* makeTable(QAbstractItemModel* model, QWidget* parent) {
  auto* t = new QTableView(parent);
  t->setModel(model);
  t->setSelectionBehavior(QAbstractItemView::SelectRows);
  t->setAlternatingRowColors(true);
  t->verticalHeader()->setDefaultSectionSize(22);
  t->horizontalHeader()->setStretchLastSection(true);
  return t;
}

/// A dock of `w` holding `content` (its object name keeps its place in saved window states).
inline QDockWidget* addDock(QMainWindow* w, const QString& title, const QString& name, QWidget* content,
                            Qt::DockWidgetArea area) {
  auto* d = new QDockWidget(title, w);
  d->setObjectName(name);
  d->setWidget(content);
  w->addDockWidget(area, d);
  return d;
}

/// 0xRRGGBB of a colour (CloudView's custom colours).
inline std::uint32_t packRgb(const QColor& c) {
  return (std::uint32_t(c.red()) << 16) | (std::uint32_t(c.green()) << 8) | std::uint32_t(c.blue());
}

}  // namespace fg::ui
