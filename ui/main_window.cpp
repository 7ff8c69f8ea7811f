#include "main_window.h"

#include <chrono>

#include <QAction>
#include <QActionGroup>
#include <QApplication>
#include <QDragEnterEvent>
#include <QDropEvent>
#include <QFileDialog>
#include <QFileInfo>
#include <QLabel>
#include <QMenuBar>
#include <QMessageBox>
#include <QMimeData>
#include <QSettings>
#include <QStatusBar>
#include <QToolBar>
#include <QtConcurrent/QtConcurrentRun>

#include "cloud_view.h"
#include "furnigraph/error.h"
#include "furnigraph/io.h"
#include "screenshot.h"

namespace fg::ui {
namespace {

LoadedCloud loadJob(const QString& path) {
  LoadedCloud r;
  r.path = path;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    r.cloud = loadCloud(path.toStdString());
    // Show world coordinates (PCL's convention: VIEWPOINT is the sensor's pose in the world).
    r.sensor = r.cloud.viewpoint;
    if (!r.sensor.isIdentity()) {
      applyViewpoint(r.cloud);
      r.note = QObject::tr("VIEWPOINT applied");
    }
    r.level = checkLevel(r.cloud);
  } catch (const std::exception& e) {
    r.error = QString::fromStdString(e.what());
  }
  r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent) {
  setWindowTitle(QStringLiteral("FurniGraph"));
  setAcceptDrops(true);
  view_ = new CloudView(this);
  setCentralWidget(view_);
  status_ = new QLabel(this);
  statusBar()->addPermanentWidget(status_, 1);
  buildMenus();
  connect(&watcher_, &QFutureWatcher<LoadedCloud>::finished, this, &MainWindow::finishJob);
  status_->setText(tr("Open a point cloud (File > Open, or drop a file here)"));
  resize(1280, 800);
}

MainWindow::~MainWindow() { watcher_.waitForFinished(); }

void MainWindow::buildMenus() {
  QMenu* file = menuBar()->addMenu(tr("&File"));
  QAction* open = file->addAction(tr("&Open cloud..."), this, [this] {
    const QStringList paths = QFileDialog::getOpenFileNames(
        this, tr("Open point clouds (several: views of one scene)"), QString(),
        tr("Point clouds (*.pcd *.ply *.png);;All files (*)"));
    if (!paths.isEmpty()) openViews(paths);
  });
  open->setShortcut(QKeySequence::Open);
  recent_ = file->addMenu(tr("Open &recent"));
  updateRecentMenu();
  QAction* save = file->addAction(tr("&Save cloud as..."), this, &MainWindow::saveCloudDialog);
  save->setShortcut(QKeySequence::SaveAs);
  file->addAction(tr("Save s&creenshot..."), this, &MainWindow::saveScreenshotDialog)
      ->setShortcut(QKeySequence(Qt::CTRL | Qt::Key_P));
  file->addSeparator();
  file->addAction(tr("&Quit"), this, &QWidget::close)->setShortcut(QKeySequence::Quit);

  QMenu* viewm = menuBar()->addMenu(tr("&View"));
  color_group_ = new QActionGroup(this);
  QAction* by_height = viewm->addAction(tr("Colour by &height"), this, [this] { setColorMode(ColorMode::Height); });
  QAction* by_rgb = viewm->addAction(tr("Colour by &RGB"), this, [this] { setColorMode(ColorMode::Rgb); });
  for (QAction* a : {by_height, by_rgb}) {
    a->setCheckable(true);
    color_group_->addAction(a);
  }
  by_height->setChecked(true);
  by_height->setShortcut(QKeySequence(Qt::Key_H));
  by_rgb->setShortcut(QKeySequence(Qt::Key_C));
  viewm->addSeparator();
  auto preset = [this, viewm](const QString& name, CloudView::Preset p, const QKeySequence& key) {
    viewm->addAction(name, this, [this, p] { view_->setCameraPreset(p); })->setShortcut(key);
  };
  preset(tr("&Reset view"), CloudView::Preset::Perspective, QKeySequence(Qt::Key_R));
  preset(tr("&Top"), CloudView::Preset::Top, QKeySequence(Qt::Key_7));
  preset(tr("&Front"), CloudView::Preset::Front, QKeySequence(Qt::Key_1));
  preset(tr("&Side"), CloudView::Preset::Side, QKeySequence(Qt::Key_3));
  preset(tr("From the se&nsor"), CloudView::Preset::Sensor, QKeySequence(Qt::Key_0));

  QMenu* tools = menuBar()->addMenu(tr("&Tools"));
  tools->addAction(tr("&Level cloud (z up, floor at z = 0)"), this, &MainWindow::levelCurrent)
      ->setShortcut(QKeySequence(Qt::CTRL | Qt::Key_L));

  QToolBar* bar = addToolBar(tr("Main"));
  bar->setObjectName(QStringLiteral("main_toolbar"));
  bar->addAction(open);
  bar->addSeparator();
  bar->addAction(by_height);
  bar->addAction(by_rgb);
}

bool MainWindow::busy() const { return watcher_.isRunning(); }

void MainWindow::setColorMode(ColorMode mode) {
  view_->setColorMode(mode);  // falls back to height when the cloud has no colour
  color_group_->actions().at(view_->colorMode() == ColorMode::Rgb ? 1 : 0)->setChecked(true);
}

void MainWindow::startJob(std::function<LoadedCloud()> job) {
  if (watcher_.isRunning()) {
    showError(tr("Still working on the previous file; try again when it is done."));
    return;
  }
  status_->setText(tr("Working..."));
  QApplication::setOverrideCursor(Qt::BusyCursor);
  watcher_.setFuture(QtConcurrent::run(std::move(job)));
}

void MainWindow::openCloud(const QString& path) {
  startJob([path] { return loadJob(path); });
}

void MainWindow::openViews(const QStringList& paths) {
  if (paths.size() == 1) return openCloud(paths.first());
  startJob([paths] {
    LoadedCloud all;
    all.path = paths.first();
    const auto t0 = std::chrono::steady_clock::now();
    try {
      for (int k = 0; k < paths.size(); ++k) {
        const Cloud raw = loadCloud(paths[k].toStdString());
        if (k == 0) all.sensor = raw.viewpoint;
        Cloud c = finitePoints(raw);
        applyViewpoint(c);
        all.cloud.points.insert(all.cloud.points.end(), c.points.begin(), c.points.end());
        if (c.hasColor()) all.cloud.rgb.insert(all.cloud.rgb.end(), c.rgb.begin(), c.rgb.end());
        all.cloud.label.insert(all.cloud.label.end(), c.size(), std::uint32_t(k));
      }
      if (all.cloud.rgb.size() != all.cloud.size()) all.cloud.rgb.clear();
      all.cloud.width = std::uint32_t(all.cloud.size());
      all.cloud.height = 1;
      all.cloud.fields = {"x", "y", "z"};
      all.level = checkLevel(all.cloud);
      all.note = QObject::tr("%1 views, VIEWPOINTs applied").arg(paths.size());
    } catch (const std::exception& e) {
      all.error = QString::fromStdString(e.what());
    }
    all.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return all;
  });
}

void MainWindow::levelCurrent() {
  if (cloud_.empty()) {
    showError(tr("Open a cloud first."));
    return;
  }
  // Core levels a cloud as the file had it: points in the sensor frame, VIEWPOINT = the sensor's
  // pose (its up axis is the floor's prior). The view shows world coordinates, so go back.
  Cloud copy = cloud_;
  const QString path = file_;
  const Pose sensor = sensor_;
  transformPoints(copy, sensor.matrix().inverse());
  copy.viewpoint = sensor;
  startJob([copy = std::move(copy), path, sensor]() mutable {
    LoadedCloud r;
    r.path = path;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      const LevelResult lr = levelCloud(copy, LevelParams{}, path.toStdString());
      r.note = QString::fromStdString(lr.summary);
      r.sensor = Pose::fromMatrix(lr.transform);  // the sensor frame's origin, after levelling
      r.level = checkLevel(copy);
      r.cloud = std::move(copy);
    } catch (const std::exception& e) {
      r.error = QString::fromStdString(e.what());
    }
    r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return r;
  });
}

void MainWindow::finishJob() {
  QApplication::restoreOverrideCursor();
  LoadedCloud r = watcher_.result();
  if (!r.error.isEmpty()) {
    status_->setText(statusText());
    showError(r.error);
    emit loadFailed(r.error);
    return;
  }
  const bool same_file = r.path == file_;
  cloud_ = std::move(r.cloud);
  file_ = r.path;
  level_ = r.level;
  note_ = r.note;
  sensor_ = r.sensor;
  view_->setSensorPose(sensor_);
  view_->setCloud(cloud_);
  color_group_->actions().at(view_->colorMode() == ColorMode::Rgb ? 1 : 0)->setChecked(true);
  view_->setCameraPreset(level_.level ? CloudView::Preset::Perspective : CloudView::Preset::Sensor);
  setWindowTitle(QStringLiteral("FurniGraph — %1").arg(QFileInfo(file_).fileName()));
  status_->setText(statusText() + QStringLiteral("  ·  %1 ms").arg(r.ms, 0, 'f', 0));
  if (!same_file) addRecent(file_);
  emit cloudLoaded(file_);
}

QString MainWindow::statusText() const {
  if (file_.isEmpty()) return tr("No cloud");
  std::size_t finite = view_->shownPoints();
  QString s = QStringLiteral("%1  ·  %2 points (%3 finite)")
                  .arg(QFileInfo(file_).fileName())
                  .arg(cloud_.size())
                  .arg(finite);
  if (cloud_.organized()) s += QStringLiteral("  ·  %1 x %2").arg(cloud_.width).arg(cloud_.height);
  s += level_.level ? tr("  ·  level") : tr("  ·  not level (Tools > Level)");
  if (!note_.isEmpty()) s += QStringLiteral("  ·  ") + note_;
  return s;
}

void MainWindow::showError(const QString& message) {
  statusBar()->showMessage(message, 10000);
  if (interactive_) QMessageBox::critical(this, tr("FurniGraph"), message);
}

void MainWindow::dragEnterEvent(QDragEnterEvent* event) {
  if (event->mimeData()->hasUrls()) event->acceptProposedAction();
}

void MainWindow::dropEvent(QDropEvent* event) {
  const auto urls = event->mimeData()->urls();
  QStringList paths;
  for (const QUrl& u : urls)
    if (u.isLocalFile()) paths << u.toLocalFile();
  if (!paths.isEmpty()) openViews(paths);
}

void MainWindow::addRecent(const QString& path) {
  QSettings settings;
  QStringList list = settings.value(QStringLiteral("recent_files")).toStringList();
  const QString abs = QFileInfo(path).absoluteFilePath();
  list.removeAll(abs);
  list.prepend(abs);
  while (list.size() > 10) list.removeLast();
  settings.setValue(QStringLiteral("recent_files"), list);
  updateRecentMenu();
}

void MainWindow::updateRecentMenu() {
  recent_->clear();
  const QStringList list = QSettings().value(QStringLiteral("recent_files")).toStringList();
  for (const QString& p : list) recent_->addAction(p, this, [this, p] { openCloud(p); });
  recent_->setEnabled(!list.isEmpty());
}

void MainWindow::saveScreenshotDialog() {
  const QString path = QFileDialog::getSaveFileName(this, tr("Save screenshot"), QStringLiteral("furnigraph.png"),
                                                    tr("PNG images (*.png)"));
  if (path.isEmpty()) return;
  try {
    saveImage(view_->renderImage(), path, /*overwrite=*/true);  // the dialog asked already
  } catch (const std::exception& e) {
    showError(QString::fromStdString(e.what()));
  }
}

void MainWindow::saveCloudDialog() {
  if (cloud_.empty()) return;
  const QString path = QFileDialog::getSaveFileName(this, tr("Save cloud"), QString(), tr("Point clouds (*.pcd *.ply)"));
  if (path.isEmpty()) return;
  try {
    SaveOptions so;
    so.overwrite = true;  // QFileDialog asked before replacing
    saveCloud(cloud_, path.toStdString(), so);
    statusBar()->showMessage(tr("Saved %1").arg(path), 5000);
  } catch (const std::exception& e) {
    showError(QString::fromStdString(e.what()));
  }
}

}  // namespace fg::ui
