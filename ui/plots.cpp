#include "plots.h"

#include <algorithm>

#include <QAreaSeries>
#include <QChart>
#include <QChartView>
#include <QComboBox>
#include <QLabel>
#include <QLegendMarker>
#include <QLineSeries>
#include <QPainter>
#include <QScatterSeries>
#include <QVBoxLayout>
#include <QValueAxis>

#include "item_models.h"

using namespace QtCharts;

namespace fg::ui {

HistogramPlot::HistogramPlot(QWidget* parent) : QWidget(parent) {
  chart_ = new QChart;
  chart_->setTitle(tr("Height histogram (§4.1)"));
  chart_->legend()->setAlignment(Qt::AlignBottom);
  QFont small = chart_->legend()->font();
  small.setPointSizeF(7.5);
  chart_->legend()->setFont(small);
  QFont title = chart_->titleFont();
  title.setPointSizeF(8.5);
  chart_->setTitleFont(title);
  chart_->setMargins(QMargins(4, 4, 4, 4));
  view_ = new QChartView(chart_, this);
  view_->setRenderHint(QPainter::Antialiasing);
  auto* l = new QVBoxLayout(this);
  l->setContentsMargins(0, 0, 0, 0);
  l->addWidget(view_);
  setExtraction(nullptr);
}

int HistogramPlot::seriesCount() const {
  return chart_->series().size();
}

void HistogramPlot::setExtraction(const ExtractionResult* r) {
  chart_->removeAllSeries();
  for (QAbstractAxis* a : chart_->axes()) chart_->removeAxis(a), delete a;
  if (!r || r->histogram.empty()) return;
  auto* axis_x = new QValueAxis;
  axis_x->setTitleText(tr("height z [m]"));
  auto* axis_y = new QValueAxis;
  axis_y->setTitleText(tr("points"));
  chart_->addAxis(axis_x, Qt::AlignBottom);
  chart_->addAxis(axis_y, Qt::AlignLeft);
  auto attach = [&](QAbstractSeries* s) {
    chart_->addSeries(s);
    s->attachAxis(axis_x);
    s->attachAxis(axis_y);
  };
  double ymax = 1;
  const double z0 = r->histogram_z0, bin = r->bin_size;
  // The peaks' bands first (behind the curves), one per kept peak.
  int kept = 0;
  for (const HistogramPeak& p : r->peaks) {
    if (!p.kept) continue;
    auto* lo = new QLineSeries;
    auto* hi = new QLineSeries;
    const double top = double(*std::max_element(r->peak_histogram.begin(), r->peak_histogram.end()));
    lo->append(p.z_lo, 0), lo->append(p.z_hi, 0);
    hi->append(p.z_lo, top), hi->append(p.z_hi, top);
    auto* band = new QAreaSeries(hi, lo);
    band->setName(tr("peaks"));
    QColor c = typeColor(ComponentType::Horizontal);
    c.setAlpha(70);
    band->setBrush(c);
    band->setPen(Qt::NoPen);
    const int k = kept++;
    attach(band);
    if (k > 0)
      for (QLegendMarker* m : chart_->legend()->markers(band)) m->setVisible(false);
    connect(band, &QAreaSeries::hovered, this,
            [this, k](const QPointF&, bool state) { emit peakHovered(state ? k : -1); });
  }
  auto* all = new QLineSeries;
  all->setName(tr("all points"));
  auto* peak = new QLineSeries;
  peak->setName(tr("for peaks"));
  for (std::size_t i = 0; i < r->histogram.size(); ++i) {
    const double z = z0 + (double(i) + 0.5) * bin;
    all->append(z, r->histogram[i]);
    if (i < r->peak_histogram.size()) peak->append(z, r->peak_histogram[i]);
    ymax = std::max(ymax, double(r->histogram[i]));
  }
  all->setPen(QPen(QColor(170, 170, 170), 1.2));
  peak->setPen(QPen(QColor(60, 60, 60), 1.5));
  attach(all);
  attach(peak);
  // A simplified curve (§4.1.2) with its vertices.
  auto attachPolyline = [&](const QString& name, const QColor& color, const std::vector<Eigen::Vector2f>& vertices) {
    auto* poly = new QLineSeries;
    poly->setName(name);
    poly->setPen(QPen(color, 2.0));
    poly->setPointsVisible(true);
    for (const Eigen::Vector2f& v : vertices) poly->append(v.x(), v.y());
    attach(poly);
  };
  attachPolyline(tr("Douglas–Peucker"), QColor(30, 100, 220), r->polyline);
  // Round 2 (docs/EXTRACTION.md): the histogram without round 1's planes and its simplification,
  // drawn when it gave a peak of its own.
  const bool round2 =
      std::any_of(r->peaks.begin(), r->peaks.end(), [](const HistogramPeak& p) { return p.round == 2 && p.kept; });
  if (round2 && r->residual_histogram.size() == r->histogram.size()) {
    auto* res = new QLineSeries;
    res->setName(tr("residual (round 2)"));
    for (std::size_t i = 0; i < r->residual_histogram.size(); ++i)
      res->append(z0 + (double(i) + 0.5) * bin, r->residual_histogram[i]);
    QPen pen(QColor(200, 90, 30), 1.5);
    pen.setStyle(Qt::DashLine);
    res->setPen(pen);
    attach(res);
    attachPolyline(tr("its Douglas–Peucker"), QColor(200, 90, 30), r->residual_polyline);
  }
  // Up to a little above the highest occupied bin (the histogram runs to max-height, 3 m).
  std::size_t last = 0;
  for (std::size_t i = 0; i < r->histogram.size(); ++i)
    if (r->histogram[i] > 0) last = i;
  axis_x->setRange(z0, z0 + bin * double(std::min(r->histogram.size(), last + 4)));
  axis_y->setRange(0, ymax * 1.05);
}

ProjectionView::ProjectionView(QWidget* parent) : QWidget(parent) {
  choice_ = new QComboBox(this);
  label_ = new QLabel(this);
  label_->setAlignment(Qt::AlignCenter);
  label_->setMinimumSize(160, 120);
  label_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Ignored);
  auto* l = new QVBoxLayout(this);
  l->setContentsMargins(0, 0, 0, 0);
  l->addWidget(choice_);
  l->addWidget(label_, 1);
  connect(choice_, qOverload<int>(&QComboBox::currentIndexChanged), this, &ProjectionView::showImage);
}

void ProjectionView::setExtraction(const ExtractionResult* r) {
  r_ = r;
  const QSignalBlocker block(choice_);
  choice_->clear();
  if (r) {
    int k = 0;
    for (const HistogramPeak& p : r->peaks)
      if (p.kept && std::size_t(k) < r->peak_images.size())
        choice_->addItem((p.round == 3   ? tr("peak %1 (round 3, a floor tile's): z %2–%3 m (§4.3.1)")
                          : p.round == 2 ? tr("peak %1 (round 2): z %2–%3 m (§4.3.1)")
                                         : tr("peak %1: z %2–%3 m (§4.3.1)"))
                             .arg(k++)
                             .arg(p.z_lo, 0, 'f', 2)
                             .arg(p.z_hi, 0, 'f', 2));
    choice_->addItem(tr("vertical structure (§4.3.2)"));
  }
  showImage(0);
}

QImage ProjectionView::render(const ProjectionImage& p, int scale) {
  if (p.width <= 0 || p.height <= 0) return {};
  QImage img(p.width * scale, p.height * scale, QImage::Format_RGB32);
  img.fill(Qt::white);
  std::uint16_t top = 1;
  for (std::uint16_t c : p.counts) top = std::max(top, c);
  QPainter painter(&img);
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x) {
      const std::size_t i = std::size_t(y) * std::size_t(p.width) + std::size_t(x);
      const int count = i < p.counts.size() ? p.counts[i] : 0;
      if (!count) continue;
      const int region = i < p.regions.size() ? p.regions[i] : -1;
      const int v = 235 - int(160.0 * std::min(1.0, double(count) / (0.5 * top)));
      const QColor c = region >= 0 ? QColor::fromHsv((region * 67) % 360, 140, 250 - (235 - v) / 2) : QColor(v, v, v);
      // Image row 0 is the smallest y: draw y up.
      painter.fillRect(x * scale, (p.height - 1 - y) * scale, scale, scale, c);
    }
  painter.setRenderHint(QPainter::Antialiasing);
  painter.setPen(QPen(QColor(200, 30, 30), 1.5));
  for (const auto& contour : p.contours) {
    QPolygonF poly;
    for (const Eigen::Vector2f& w : contour)
      poly << QPointF((w.x() - p.origin.x()) / p.cell * scale, (p.height - (w.y() - p.origin.y()) / p.cell) * scale);
    painter.drawPolygon(poly);
  }
  return img;
}

void ProjectionView::showImage(int k) {
  image_ = QImage();
  if (r_ && k >= 0) {
    const ProjectionImage* p =
        std::size_t(k) < r_->peak_images.size() ? &r_->peak_images[std::size_t(k)] : &r_->vertical_image;
    const int scale = std::max(1, std::min(6, 600 / std::max(1, std::max(p->width, p->height))));
    image_ = render(*p, scale);
  }
  if (image_.isNull())
    label_->setText(tr("No projection images yet: extract the components."));
  else
    label_->setPixmap(QPixmap::fromImage(image_).scaled(label_->size(), Qt::KeepAspectRatio, Qt::SmoothTransformation));
}

}  // namespace fg::ui
