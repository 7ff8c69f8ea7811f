// JobRunner: the one way ui/ runs work off the GUI thread (the workbench's pipeline runs and file
// loads, the inspector's scene loads). One job is current at a time; starting another cancels
// the current one and supersedes it, and a superseded job's result is dropped.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <QFutureWatcher>
#include <QObject>
#include <QString>
#include <QtConcurrent/QtConcurrentRun>

#include "furnigraph/progress.h"

namespace fg::ui {

/// Thread-safe core::Progress whose cancel flag the GUI sets.
class CancelFlag : public Progress {
 public:
  void update(double fraction, std::string_view stage) override;
  bool cancelled() const override { return cancel_.load(); }
  void cancel() { cancel_ = true; }
  /// Latest report (read from the GUI thread).
  double fraction() const { return fraction_.load(); }
  QString stage() const;

 private:
  std::atomic<bool> cancel_{false};
  std::atomic<double> fraction_{0.0};
  mutable std::mutex mutex_;
  std::string stage_;
};

/// Runs jobs on Qt's thread pool for the GUI thread. Each job has its own CancelFlag and a
/// generation number. `start` cancels the current job and supersedes it: its `done` never runs.
/// The current job's `done` runs on the GUI thread once it has finished *and no older job is
/// still running*, so when `done` touches what the GUI owns, no worker is reading it. busy() is
/// true while any job runs (a superseded one may still be winding down after its cancel).
class JobRunner : public QObject {
  Q_OBJECT
 public:
  explicit JobRunner(QObject* parent = nullptr) : QObject(parent) {}
  /// stop(): no `done` runs after the owner is gone.
  ~JobRunner() override { stop(); }

  /// Starts `work` (on a worker thread; it must catch its own exceptions: one that escapes drops
  /// the result) and, when it is the current job at the end, `done` with its result (GUI thread).
  /// Returns the job's generation.
  template <class R>
  int start(std::function<R(CancelFlag&)> work, std::function<void(R&)> done);
  /// Cancels the current job (its `done` still runs, with whatever it returns when cancelled).
  void cancel();
  bool busy() const { return running_ > 0; }
  int generation() const { return generation_; }
  /// The current job's progress and cancel flag; null when no job is current.
  const CancelFlag* progress() const { return flag_.get(); }
  /// Blocks until every job has ended and the current one's `done` has run (tests, closing).
  void wait();
  /// Cancels every job, drops the current one's `done` and blocks until every worker has ended.
  void stop();

 signals:
  /// A job was superseded (its generation): its result will be dropped.
  void superseded(int generation);

 private:
  void retire(QFutureWatcher<void>* w);

  int generation_ = 0;
  int running_ = 0;
  std::shared_ptr<CancelFlag> flag_;
  std::function<void()> deliver_;  ///< the current job's `done`, once it has finished
  std::vector<QFutureWatcher<void>*> watchers_;
};

template <class R>
int JobRunner::start(std::function<R(CancelFlag&)> work, std::function<void(R&)> done) {
  if (flag_) {
    flag_->cancel();
    emit superseded(generation_);
  }
  deliver_ = nullptr;
  const int gen = ++generation_;
  auto flag = std::make_shared<CancelFlag>();
  flag_ = flag;
  auto out = std::make_shared<std::optional<R>>();
  auto* w = new QFutureWatcher<void>(this);
  watchers_.push_back(w);
  ++running_;
  connect(w, &QFutureWatcher<void>::finished, this, [this, w, gen, out, done = std::move(done)] {
    if (gen == generation_ && out->has_value()) deliver_ = [out, done] { done(**out); };
    retire(w);
  });
  w->setFuture(QtConcurrent::run([work = std::move(work), flag, out] {
    try {
      out->emplace(work(*flag));
    } catch (...) {  // dropped (documented): the job's own code reports its errors in R
    }
  }));
  return gen;
}

}  // namespace fg::ui
