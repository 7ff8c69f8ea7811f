// The extraction's intermediate products (thesis §4.1–4.3): the height histogram with the
// Douglas–Peucker polyline and the peaks' bands (Qt Charts), and the floor-projection images with
// their contours. Hovering a peak's band reports it (the 3D view highlights its points).
#pragma once

#include <QImage>
#include <QWidget>

#include "furnigraph/components.h"

class QComboBox;
class QLabel;
namespace QtCharts {
class QChartView;
class QChart;
}  // namespace QtCharts

namespace fg::ui {

class HistogramPlot : public QWidget {
  Q_OBJECT
 public:
  explicit HistogramPlot(QWidget* parent = nullptr);
  /// Draws the histogram of `r` (nothing when it has none).
  void setExtraction(const ExtractionResult* r);
  /// Number of series drawn (histogram, peak histogram, polyline, one band per kept peak); tests.
  int seriesCount() const;
  /// Emits peakHovered for kept peak `k` (as hovering its band does); tests.
  void hoverPeak(int k) { emit peakHovered(k); }

 signals:
  /// Index into the kept peaks (ExtractionResult::peak_point_indices), -1 when the pointer leaves.
  void peakHovered(int kept_peak);

 private:
  QtCharts::QChartView* view_;
  QtCharts::QChart* chart_;
};

/// The floor-projection image of one kept peak (or the vertical-structure histogram) with the
/// contours of its regions.
class ProjectionView : public QWidget {
  Q_OBJECT
 public:
  explicit ProjectionView(QWidget* parent = nullptr);
  void setExtraction(const ExtractionResult* r);
  /// The image shown (cells scaled up), for tests and screenshots.
  QImage image() const { return image_; }
  /// Renders a projection image with its region colours and contours at `scale` px per cell.
  static QImage render(const ProjectionImage& p, int scale);

 private:
  void showImage(int k);
  const ExtractionResult* r_ = nullptr;
  QComboBox* choice_;
  QLabel* label_;
  QImage image_;
};

}  // namespace fg::ui
