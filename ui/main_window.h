// The FurniGraph main window: thin; each tool lives in its own class (issue 7 adds the panels).
#pragma once

#include <QFutureWatcher>
#include <QMainWindow>
#include <QString>

#include "furnigraph/cloud.h"
#include "furnigraph/level.h"

class QLabel;
class QActionGroup;
class QMenu;

namespace fg::ui {

class CloudView;

/// What a background load produces.
struct LoadedCloud {
  QString path;
  Cloud cloud;
  LevelCheck level;
  QString error;  ///< empty on success
  QString note;   ///< what was done (e.g. "levelled on the floor ...")
  double ms = 0;
};

class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  explicit MainWindow(QWidget* parent = nullptr);
  ~MainWindow() override;

  /// Loads a cloud off the GUI thread; emits cloudLoaded or loadFailed. The current cloud stays
  /// shown until the new one is ready, and stays if loading fails.
  void openCloud(const QString& path);
  /// Levels the current cloud off the GUI thread (Tools > Level).
  void levelCurrent();
  /// Message boxes for errors (off in tests and --screenshot: errors only go to the signal).
  void setInteractive(bool on) { interactive_ = on; }
  bool busy() const;

  CloudView* view() const { return view_; }
  const Cloud& cloud() const { return cloud_; }
  QString currentFile() const { return file_; }
  QString statusText() const;

 signals:
  void cloudLoaded(const QString& path);
  void loadFailed(const QString& message);

 protected:
  void dragEnterEvent(QDragEnterEvent* event) override;
  void dropEvent(QDropEvent* event) override;

 private:
  void buildMenus();
  void startJob(std::function<LoadedCloud()> job);
  void finishJob();
  void showError(const QString& message);
  void addRecent(const QString& path);
  void updateRecentMenu();
  void saveScreenshotDialog();
  void saveCloudDialog();

  CloudView* view_ = nullptr;
  QLabel* status_ = nullptr;
  QMenu* recent_ = nullptr;
  QActionGroup* color_group_ = nullptr;
  QFutureWatcher<LoadedCloud> watcher_;
  Cloud cloud_;
  QString file_;
  LevelCheck level_;
  QString note_;
  bool interactive_ = true;
};

}  // namespace fg::ui
