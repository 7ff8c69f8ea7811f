// Render tests: compare an image with a committed baseline in tests/ui/baselines/ (FG_BASELINE_DIR).
#pragma once

#include <cstdlib>
#include <utility>

#include <QDir>
#include <QImage>
#include <QString>

/// Mean absolute difference per channel (0..255) and the share of pixels differing by more than 64.
inline std::pair<double, double> imageDifference(const QImage& a, const QImage& b) {
  const QImage x = a.convertToFormat(QImage::Format_RGB32), y = b.convertToFormat(QImage::Format_RGB32);
  if (x.size() != y.size()) return {255.0, 1.0};
  double sum = 0;
  std::size_t big = 0;
  for (int r = 0; r < x.height(); ++r) {
    const QRgb* p = reinterpret_cast<const QRgb*>(x.constScanLine(r));
    const QRgb* q = reinterpret_cast<const QRgb*>(y.constScanLine(r));
    for (int c = 0; c < x.width(); ++c) {
      const int d = std::abs(qRed(p[c]) - qRed(q[c])) + std::abs(qGreen(p[c]) - qGreen(q[c])) +
                    std::abs(qBlue(p[c]) - qBlue(q[c]));
      sum += d / 3.0;
      big += d / 3 > 64;
    }
  }
  const double n = double(x.width()) * x.height();
  return {sum / n, double(big) / n};
}

/// Compares with tests/ui/baselines/NAME.png; writes the actual image beside the test binary on
/// failure (and creates a missing baseline there, to be reviewed and committed).
inline bool matchesBaseline(const QImage& actual, const QString& name, QString* why) {
  const QString base = QStringLiteral(FG_BASELINE_DIR "/") + name + QStringLiteral(".png");
  const QString out = QDir::current().filePath(name + QStringLiteral(".actual.png"));
  QImage expected(base);
  if (expected.isNull()) {
    actual.save(out);
    *why = QStringLiteral("no baseline %1 (the actual image is %2)").arg(base, out);
    return false;
  }
  const auto [mean, share] = imageDifference(actual, expected);
  if (mean <= 6.0 && share <= 0.03) return true;
  actual.save(out);
  *why = QStringLiteral("%1 differs from %2: mean %3/255, %4 % of pixels by > 64 (actual: %5)")
             .arg(name, base)
             .arg(mean, 0, 'f', 2)
             .arg(100 * share, 0, 'f', 2)
             .arg(out);
  return false;
}
