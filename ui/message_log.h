// The message log (a dock, like CloudCompare's console): every note, warning, verdict and error
// the window and core report, one time-stamped line each, read-only and copyable.
#pragma once

#include <QDateTime>
#include <QPlainTextEdit>
#include <QString>
#include <QVector>

namespace fg::ui {

enum class LogLevel { Info, Warning, Error };

class MessageLog : public QPlainTextEdit {
  Q_OBJECT
 public:
  struct Entry {
    QDateTime time;
    LogLevel level = LogLevel::Info;
    QString text;
  };
  explicit MessageLog(QWidget* parent = nullptr);
  /// Appends "hh:mm:ss  warning: text" (one line per line of `text`) and scrolls to it.
  void add(LogLevel level, const QString& text);
  const QVector<Entry>& entries() const { return entries_; }
  /// The whole log as plain text (what Copy all puts on the clipboard).
  QString text() const { return toPlainText(); }

 protected:
  void contextMenuEvent(QContextMenuEvent* event) override;

 private:
  QVector<Entry> entries_;
};

}  // namespace fg::ui
