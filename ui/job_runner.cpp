#include "job_runner.h"

#include <algorithm>

#include <QCoreApplication>

namespace fg::ui {

void CancelFlag::update(double fraction, std::string_view stage) {
  fraction_ = fraction;
  std::lock_guard<std::mutex> lock(mutex_);
  stage_.assign(stage);
}

QString CancelFlag::stage() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return QString::fromStdString(stage_);
}

void JobRunner::cancel() {
  if (flag_) flag_->cancel();
}

void JobRunner::retire(QFutureWatcher<void>* w) {
  watchers_.erase(std::remove(watchers_.begin(), watchers_.end(), w), watchers_.end());
  w->deleteLater();
  --running_;
  if (running_ > 0) return;
  // Every job has ended: the current one is delivered (unless its work threw), and no job is current.
  std::function<void()> d = std::move(deliver_);
  deliver_ = nullptr;
  flag_.reset();
  if (d) d();
}

void JobRunner::wait() {
  while (busy()) {
    for (QFutureWatcher<void>* w : std::vector<QFutureWatcher<void>*>(watchers_)) w->waitForFinished();
    // The watchers' finished signals (and so retire and `done`) arrive through the event loop.
    QCoreApplication::processEvents();
  }
}

void JobRunner::stop() {
  deliver_ = nullptr;
  cancel();
  for (QFutureWatcher<void>* w : watchers_) {
    w->disconnect(this);
    w->waitForFinished();
    delete w;  // with its finished signal, if still queued
  }
  watchers_.clear();
  running_ = 0;
  flag_.reset();
}

}  // namespace fg::ui
