#pragma once

#include <QImage>
#include <QString>

namespace fg::ui {

/// Saves `image` as PNG atomically through core's writer (never a half-written file).
/// Throws fg::InputError / fg::OutputError.
void saveImage(const QImage& image, const QString& path, bool overwrite);

/// Share of pixels that differ from their row's most common colour (0 = only the background).
double nonBackgroundFraction(const QImage& image);

}  // namespace fg::ui
