// JobRunner (ui/job_runner.h), the one way ui/ runs work off the GUI thread: results arrive on the
// GUI thread, a newer job supersedes an older one (the older one's result is dropped), the
// current job's result waits for every older job to end, cancel and stop.
#include <atomic>
#include <chrono>
#include <thread>

#include <QSignalSpy>
#include <QThread>
#include <QtTest>

#include "job_runner.h"

using fg::ui::CancelFlag;
using fg::ui::JobRunner;

namespace {

/// A job that runs until cancelled (or `ms` at most), then says whether it was.
std::function<QString(CancelFlag&)> untilCancelled(const QString& name, int ms = 10000) {
  return [name, ms](CancelFlag& f) {
    const auto t0 = std::chrono::steady_clock::now();
    while (!f.cancelled() && std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(ms))
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    return f.cancelled() ? name + QStringLiteral(" cancelled") : name;
  };
}

/// A job that runs until cancelled, then sets `ended`.
std::function<int(CancelFlag&)> untilCancelledThen(std::atomic<bool>& ended) {
  return [&ended](CancelFlag& f) {
    while (!f.cancelled()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ended = true;
    return 0;
  };
}

}  // namespace

class JobRunnerTest : public QObject {
  Q_OBJECT
 private slots:
  void aJobsResultArrivesOnTheGuiThread() {
    JobRunner jobs;
    QThread* worker = nullptr;
    QThread* delivered_on = nullptr;
    int result = 0, calls = 0;
    jobs.start<int>(
        [&worker](CancelFlag& f) {
          worker = QThread::currentThread();
          f.update(0.5, "half");
          return 42;
        },
        [&](int& r) {
          delivered_on = QThread::currentThread();
          result = r, ++calls;
        });
    QVERIFY(jobs.busy());
    QVERIFY(jobs.progress() != nullptr);
    jobs.wait();
    QCOMPARE(result, 42);
    QCOMPARE(calls, 1);
    QCOMPARE(delivered_on, QThread::currentThread());
    QVERIFY(worker != QThread::currentThread());
    QVERIFY(!jobs.busy());
    QVERIFY(jobs.progress() == nullptr);
    QCOMPARE(jobs.generation(), 1);
  }

  void aNewerJobSupersedesAnOlderOneWhoseResultIsDropped() {
    JobRunner jobs;
    QSignalSpy superseded(&jobs, &JobRunner::superseded);
    QStringList got;
    auto done = [&got](QString& r) { got << r; };
    const int first = jobs.start<QString>(untilCancelled(QStringLiteral("first")), done);
    QTest::qWait(20);
    const int second = jobs.start<QString>(untilCancelled(QStringLiteral("second"), 50), done);
    QCOMPARE(second, first + 1);
    QCOMPARE(superseded.count(), 1);
    QCOMPARE(superseded.at(0).at(0).toInt(), first);
    jobs.wait();
    QCOMPARE(got, QStringList{QStringLiteral("second")});  // the first was cancelled, and dropped
  }

  void theCurrentResultWaitsForOlderJobsToEnd() {
    // The older job ignores its cancel for a while (a stage that does not poll): the newer one's
    // result must not arrive while the older one still runs (it may read what `done` replaces).
    JobRunner jobs;
    std::atomic<bool> old_running{true};
    bool old_done_when_delivered = false;
    jobs.start<int>(
        [&old_running](CancelFlag&) {
          std::this_thread::sleep_for(std::chrono::milliseconds(300));
          old_running = false;
          return 1;
        },
        [](int&) { QFAIL("a superseded job's result was delivered"); });
    jobs.start<int>([](CancelFlag&) { return 2; }, [&](int&) { old_done_when_delivered = !old_running; });
    QTest::qWait(50);
    QVERIFY(jobs.busy());  // the older one is still winding down
    jobs.wait();
    QVERIFY(old_done_when_delivered);
  }

  void cancelEndsTheCurrentJobAndItsResultSaysSo() {
    JobRunner jobs;
    QString got;
    jobs.start<QString>(untilCancelled(QStringLiteral("job")), [&got](QString& r) { got = r; });
    QTest::qWait(20);
    jobs.cancel();
    jobs.wait();
    QCOMPARE(got, QStringLiteral("job cancelled"));
  }

  void stopWaitsForEveryJobAndDeliversNothing() {
    bool delivered = false;
    std::atomic<bool> ended{false};
    {
      JobRunner jobs;
      jobs.start<int>(untilCancelledThen(ended), [&delivered](int&) { delivered = true; });
      QTest::qWait(20);
      jobs.stop();
      QVERIFY(ended);
      QVERIFY(!jobs.busy());
      QTest::qWait(20);
    }
    QVERIFY(!delivered);
    // The destructor stops too: a job still running when its runner goes ends first.
    ended = false;
    {
      JobRunner jobs;
      jobs.start<int>(untilCancelledThen(ended), [&delivered](int&) { delivered = true; });
    }
    QVERIFY(ended);
    QVERIFY(!delivered);
  }

  void aJobThatThrowsDeliversNothingAndLeavesTheRunnerIdle() {
    JobRunner jobs;
    bool delivered = false;
    jobs.start<int>([](CancelFlag&) -> int { throw std::runtime_error("x"); },
                    [&delivered](int&) { delivered = true; });
    jobs.wait();
    QVERIFY(!delivered);
    QVERIFY(!jobs.busy());
    QVERIFY(jobs.progress() == nullptr);  // no job is current
    QSignalSpy superseded(&jobs, &JobRunner::superseded);
    int r = 0;
    jobs.start<int>([](CancelFlag&) { return 7; }, [&r](int& v) { r = v; });
    jobs.wait();
    QCOMPARE(r, 7);
    QCOMPARE(superseded.count(), 0);  // the job that threw had ended: nothing was superseded
  }
};

QTEST_GUILESS_MAIN(JobRunnerTest)
#include "test_job_runner.moc"
