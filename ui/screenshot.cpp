#include "screenshot.h"

#include <QBuffer>
#include <QHash>
#include <ostream>

#include "furnigraph/error.h"
#include "furnigraph/io.h"

namespace fg::ui {

void saveImage(const QImage& image, const QString& path, bool overwrite) {
  if (image.isNull()) throw OutputError(path.toStdString(), "nothing was rendered");
  QByteArray bytes;
  QBuffer buffer(&bytes);
  buffer.open(QIODevice::WriteOnly);
  if (!image.save(&buffer, "PNG")) throw OutputError(path.toStdString(), "PNG encoding failed");
  writeFileAtomically(path.toStdString(), overwrite,
                      [&](std::ostream& os) { os.write(bytes.constData(), std::streamsize(bytes.size())); });
}

double nonBackgroundFraction(const QImage& image) {
  // The background is a vertical gradient: each row's most common colour is its background.
  if (image.isNull() || image.width() == 0 || image.height() == 0) return 0.0;
  const QImage img = image.convertToFormat(QImage::Format_RGB32);
  long long foreground = 0, total = 0;
  for (int y = 0; y < img.height(); ++y) {
    QHash<QRgb, int> counts;
    const auto* row = reinterpret_cast<const QRgb*>(img.constScanLine(y));
    for (int x = 0; x < img.width(); ++x) ++counts[row[x]];
    int most = 0;
    for (auto it = counts.cbegin(); it != counts.cend(); ++it) most = std::max(most, it.value());
    foreground += img.width() - most;
    total += img.width();
  }
  return double(foreground) / double(total);
}

}  // namespace fg::ui
