#include "message_log.h"

#include <QApplication>
#include <QClipboard>
#include <QContextMenuEvent>
#include <QFontDatabase>
#include <QMenu>
#include <QScrollBar>

namespace fg::ui {

MessageLog::MessageLog(QWidget* parent) : QPlainTextEdit(parent) {
  setObjectName(QStringLiteral("message_log"));
  setReadOnly(true);  // selectable and copyable (Ctrl+C, the context menu's Copy and Select All)
  setLineWrapMode(QPlainTextEdit::NoWrap);
  setMaximumBlockCount(10000);  // a long session keeps its last ten thousand lines
  setFont(QFontDatabase::systemFont(QFontDatabase::FixedFont));
  setPlaceholderText(tr("Messages: what was opened, run, saved; warnings and errors"));
}

void MessageLog::contextMenuEvent(QContextMenuEvent* event) {
  // The standard menu (Copy, Select All) and two more: Copy all, Clear.
  QMenu* menu = createStandardContextMenu();
  menu->addSeparator();
  menu->addAction(tr("Copy all"), this, [this] { QApplication::clipboard()->setText(toPlainText()); });
  menu->addAction(tr("Clear"), this, [this] {
    clear();
    entries_.clear();
  });
  menu->exec(event->globalPos());
  delete menu;
}

void MessageLog::add(LogLevel level, const QString& text) {
  const QDateTime now = QDateTime::currentDateTime();
  entries_.push_back({now, level, text});
  const QString stamp = now.toString(QStringLiteral("HH:mm:ss"));
  const QString tag = level == LogLevel::Error     ? tr("error: ")
                      : level == LogLevel::Warning ? tr("warning: ")
                                                   : QString();
  const QStringList lines = text.split(QLatin1Char('\n'));
  for (int k = 0; k < lines.size(); ++k)
    appendPlainText((k == 0 ? stamp + QStringLiteral("  ") + tag : QStringLiteral("          ")) + lines[k]);
  verticalScrollBar()->setValue(verticalScrollBar()->maximum());
}

}  // namespace fg::ui
