// The FurniGraph main window: thin; each tool lives in its own class (issue 7 adds the panels).
#pragma once

#include <QFutureWatcher>
#include <QMainWindow>
#include <QString>

#include "furnigraph/cloud.h"
#include "cloud_view.h"
#include "furnigraph/level.h"

class QLabel;
class QActionGroup;
class QMenu;

namespace fg::ui {


/// What a background load produces.
struct LoadedCloud {
  QString path;
  Cloud cloud;
  LevelCheck level;
  QString error;  ///< empty on success
  QString note;   ///< what was done (e.g. "levelled on the floor ...")
  Pose sensor;    ///< the VIEWPOINT the file had (the points are shown in the world frame)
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
  /// Opens several views of one scene (each brought into the world frame by its VIEWPOINT) and
  /// shows them together; the label field is replaced by the view's index.
  void openViews(const QStringList& paths);
  /// Levels the current cloud off the GUI thread (Tools > Level).
  void levelCurrent();
  /// Message boxes for errors (off in tests and --screenshot: errors only go to the signal).
  void setInteractive(bool on) { interactive_ = on; }
  bool busy() const;
  /// Colours the view (and checks the matching View menu action).
  void setColorMode(ColorMode mode);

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
  Pose sensor_;  ///< the sensor's pose in the frame of cloud_
  QString note_;
  bool interactive_ = true;
};

}  // namespace fg::ui
