#include "cloud_view.h"

#include <algorithm>
#include <cmath>

#include <QElapsedTimer>
#include <QMouseEvent>
#include <QTimer>

#include <vtkActor.h>
#include <vtkBillboardTextActor3D.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCommand.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkPointData.h>
#include <vtkPointPicker.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>

namespace fg::ui {

void heightColor(float t, unsigned char rgb[3]) {
  // A short viridis-like ramp, linearly interpolated.
  static const float kStops[6][3] = {{68, 1, 84},   {59, 82, 139},  {33, 145, 140},
                                     {94, 201, 98}, {190, 223, 38}, {253, 231, 37}};
  t = std::clamp(t, 0.0f, 1.0f) * 5.0f;
  const int i = std::min(4, int(t));
  const float f = t - float(i);
  for (int c = 0; c < 3; ++c) rgb[c] = static_cast<unsigned char>(kStops[i][c] + f * (kStops[i + 1][c] - kStops[i][c]));
}

CloudView::CloudView(QWidget* parent) : QVTKOpenGLNativeWidget(parent) {
  auto window = vtkSmartPointer<vtkGenericOpenGLRenderWindow>::New();
  setRenderWindow(window);
  renderer_ = vtkSmartPointer<vtkRenderer>::New();
  renderer_->SetBackground(0.12, 0.13, 0.15);
  renderer_->SetBackground2(0.30, 0.32, 0.36);
  renderer_->GradientBackgroundOn();
  window->AddRenderer(renderer_);
  poly_ = vtkSmartPointer<vtkPolyData>::New();
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(poly_);
  actor_ = vtkSmartPointer<vtkActor>::New();
  actor_->SetMapper(mapper);
  actor_->GetProperty()->SetPointSize(2.0f);
  actor_->VisibilityOff();
  renderer_->AddActor(actor_);
  // Before every frame (a refresh, the user turning the camera, an offscreen grab): the labels
  // laid out on the screen so that none overlaps another or runs off the view's edge.
  auto before_render = vtkSmartPointer<vtkCallbackCommand>::New();
  before_render->SetClientData(this);
  before_render->SetCallback(
      [](vtkObject*, unsigned long, void* self, void*) { static_cast<CloudView*>(self)->layoutLabels(); });
  renderer_->AddObserver(vtkCommand::StartEvent, before_render);
  auto lines = [this](vtkSmartPointer<vtkPolyData>& poly, vtkSmartPointer<vtkActor>& actor, float width) {
    poly = vtkSmartPointer<vtkPolyData>::New();
    auto m = vtkSmartPointer<vtkPolyDataMapper>::New();
    m->SetInputData(poly);
    actor = vtkSmartPointer<vtkActor>::New();
    actor->SetMapper(m);
    actor->GetProperty()->SetLineWidth(width);
    actor->GetProperty()->LightingOff();
    actor->SetPickable(false);
    actor->VisibilityOff();
    renderer_->AddActor(actor);
  };
  lines(overlay_poly_, overlay_actor_, 2.0f);
  lines(arrow_poly_, arrow_actor_, 4.0f);
}

CloudView::~CloudView() = default;

std::shared_ptr<const PreparedCloud> CloudView::prepare(const Cloud& cloud) {
  auto out = std::make_shared<PreparedCloud>();
  out->points.reserve(cloud.size());
  out->index.reserve(cloud.size());
  if (cloud.hasColor()) out->rgb.reserve(cloud.size());
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = Eigen::Vector3f::Constant(-1e30f);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.points[i];
    if (!p.allFinite()) continue;
    out->points.push_back(p);
    out->index.push_back(int(i));
    if (cloud.hasColor()) out->rgb.push_back(cloud.rgb[i]);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  out->lo = lo;
  out->hi = hi;
  return out;
}

void CloudView::setCloud(const Cloud& cloud) {
  setPrepared(prepare(cloud));
}

void CloudView::setPrepared(std::shared_ptr<const PreparedCloud> cloud) {
  src_ = cloud ? std::move(cloud) : std::make_shared<const PreparedCloud>();
  src_custom_.clear();
  lo_ = src_->lo;
  hi_ = src_->hi;
  finite_ = src_->points.size();
  if ((mode_ == ColorMode::Rgb && src_->rgb.empty()) || mode_ == ColorMode::Custom) mode_ = ColorMode::Height;
  rebuild();
}

void CloudView::rebuild() {
  // Level of detail: above the budget every k-th finite point is drawn. The budget follows the
  // frame time (refresh): it starts small and doubles while frames are fast, so a GPU soon draws
  // every point and a software renderer stays interactive (docs/WORKBENCH.md).
  const std::size_t n = src_->points.size();
  const std::size_t stride = budget_ > 0 && n > budget_ ? (n + budget_ - 1) / budget_ : 1;
  stride_ = stride;
  auto pts = vtkSmartPointer<vtkPoints>::New();
  pts->SetDataTypeToFloat();
  pts->Allocate(vtkIdType(n / stride + 1));
  z_.clear();
  rgb_.clear();
  custom_.clear();
  shown_index_.clear();
  for (std::size_t j = 0; j < n; j += stride) {
    const Eigen::Vector3f& p = src_->points[j];
    pts->InsertNextPoint(p.x(), p.y(), p.z());
    z_.push_back(p.z());
    shown_index_.push_back(src_->index[j]);
    if (!src_->rgb.empty()) rgb_.push_back(src_->rgb[j]);
    if (!src_custom_.empty()) custom_.push_back(src_custom_[j]);
  }
  shown_ = z_.size();
  auto verts = vtkSmartPointer<vtkCellArray>::New();
  verts->AllocateExact(vtkIdType(shown_), vtkIdType(shown_));
  for (vtkIdType i = 0; i < vtkIdType(shown_); ++i) verts->InsertNextCell(1, &i);
  poly_->Initialize();
  poly_->SetPoints(pts);
  poly_->SetVerts(verts);
  updateColors();
  actor_->SetVisibility(shown_ > 0);
}

void CloudView::clear() {
  src_ = std::make_shared<const PreparedCloud>();
  src_custom_.clear();
  finite_ = 0;
  poly_->Initialize();
  z_.clear();
  rgb_.clear();
  custom_.clear();
  shown_index_.clear();
  shown_ = 0;
  actor_->VisibilityOff();
  refresh();
}

void CloudView::setColorMode(ColorMode mode) {
  mode_ = ((mode == ColorMode::Rgb && rgb_.empty()) || (mode == ColorMode::Custom && custom_.empty()))
              ? ColorMode::Height
              : mode;
  updateColors();
  refresh();
}

void CloudView::updateColors() {
  auto colors = vtkSmartPointer<vtkUnsignedCharArray>::New();
  colors->SetNumberOfComponents(3);
  colors->SetName("colors");
  colors->SetNumberOfTuples(vtkIdType(shown_));
  // Height ramp between robust bounds (2nd and 98th percentile) so one outlier does not flatten it.
  float zlo = 0, zhi = 1;
  if (!z_.empty()) {
    std::vector<float> s = z_;
    const std::size_t a = s.size() / 50, b = s.size() - 1 - s.size() / 50;
    std::nth_element(s.begin(), s.begin() + std::ptrdiff_t(a), s.end());
    zlo = s[a];
    std::nth_element(s.begin(), s.begin() + std::ptrdiff_t(b), s.end());
    zhi = s[b];
    if (zhi - zlo < 1e-3f) zhi = zlo + 1e-3f;
  }
  for (std::size_t i = 0; i < shown_; ++i) {
    unsigned char c[3];
    if (mode_ == ColorMode::Rgb || mode_ == ColorMode::Custom) {
      const std::uint32_t v = mode_ == ColorMode::Rgb ? rgb_[i] : custom_[i];
      c[0] = static_cast<unsigned char>(v >> 16);
      c[1] = static_cast<unsigned char>(v >> 8);
      c[2] = static_cast<unsigned char>(v);
    } else {
      heightColor((z_[i] - zlo) / (zhi - zlo), c);
    }
    colors->SetTypedTuple(vtkIdType(i), c);
  }
  poly_->GetPointData()->SetScalars(colors);
  poly_->Modified();
}

void CloudView::setCameraPreset(Preset preset, double zoom) {
  vtkCamera* cam = renderer_->GetActiveCamera();
  cam->SetViewAngle(30.0);
  const Eigen::Vector3f c = shown_ ? Eigen::Vector3f(0.5f * (lo_ + hi_)) : Eigen::Vector3f::Zero();
  cam->SetFocalPoint(c.x(), c.y(), c.z());
  switch (preset) {
    case Preset::Top:
      cam->SetPosition(c.x(), c.y(), c.z() + 10);
      cam->SetViewUp(0, 1, 0);
      break;
    case Preset::Front:
      cam->SetPosition(c.x(), c.y() - 10, c.z());
      cam->SetViewUp(0, 0, 1);
      break;
    case Preset::Side:
      cam->SetPosition(c.x() + 10, c.y(), c.z());
      cam->SetViewUp(0, 0, 1);
      break;
    case Preset::Sensor: {  // from the sensor: its optical frame, z forward, y down
      const Eigen::Isometry3f t = sensor_.matrix();
      const Eigen::Vector3f eye = t.translation(), ahead = t * Eigen::Vector3f(0, 0, 1),
                            up = t.linear() * Eigen::Vector3f(0, -1, 0);
      cam->SetPosition(eye.x(), eye.y(), eye.z());
      cam->SetFocalPoint(ahead.x(), ahead.y(), ahead.z());
      cam->SetViewUp(up.x(), up.y(), up.z());
      cam->SetViewAngle(45.0);  // about a Kinect's vertical field of view
      renderer_->ResetCameraClippingRange();
      refresh();
      return;
    }
    case Preset::Perspective:
      cam->SetPosition(c.x() - 6, c.y() - 8, c.z() + 6);
      cam->SetViewUp(0, 0, 1);
      break;
  }
  renderer_->ResetCamera();
  cam->Zoom(zoom);  // ResetCamera fits the bounding sphere; a room fills the view better closer
  renderer_->ResetCameraClippingRange();
  refresh();
}

void CloudView::frameSphere(const Eigen::Vector3f& center, float radius) {
  vtkCamera* cam = renderer_->GetActiveCamera();
  double pos[3], focal[3];
  cam->GetPosition(pos);
  cam->GetFocalPoint(focal);
  Eigen::Vector3d dir(pos[0] - focal[0], pos[1] - focal[1], pos[2] - focal[2]);
  if (dir.norm() < 1e-9) dir = Eigen::Vector3d(-6, -8, 6);
  // The distance at which a sphere of `radius` fills the view angle (with a margin).
  const double half = 0.5 * cam->GetViewAngle() * M_PI / 180.0;
  const double dist = 2.0 * double(std::max(radius, 0.05f)) / std::sin(half);  // with its surroundings
  const Eigen::Vector3d c = center.cast<double>(), eye = c + dir.normalized() * dist;
  cam->SetFocalPoint(c.x(), c.y(), c.z());
  cam->SetPosition(eye.x(), eye.y(), eye.z());
  renderer_->ResetCameraClippingRange();
  refresh();
}

Eigen::Vector3f CloudView::focalPoint() const {
  double f[3];
  renderer_->GetActiveCamera()->GetFocalPoint(f);
  return Eigen::Vector3f(float(f[0]), float(f[1]), float(f[2]));
}

void CloudView::setCustomColors(const std::vector<std::uint32_t>& rgb) {
  src_custom_.resize(src_->index.size());
  for (std::size_t j = 0; j < src_->index.size(); ++j) {
    const std::size_t k = std::size_t(src_->index[j]);
    src_custom_[j] = k < rgb.size() ? rgb[k] : 0x808080u;
  }
  custom_.resize(shown_);
  for (std::size_t i = 0; i < shown_; ++i) custom_[i] = src_custom_[i * stride_];
  mode_ = ColorMode::Custom;
  updateColors();
}

namespace {

void addLine(vtkPoints* pts, vtkCellArray* cells, vtkUnsignedCharArray* colors, const Eigen::Vector3f& a,
             const Eigen::Vector3f& b, const QColor& c) {
  const vtkIdType ia = pts->InsertNextPoint(a.x(), a.y(), a.z()), ib = pts->InsertNextPoint(b.x(), b.y(), b.z());
  const vtkIdType ids[2] = {ia, ib};
  cells->InsertNextCell(2, ids);
  const unsigned char rgb[3] = {static_cast<unsigned char>(c.red()), static_cast<unsigned char>(c.green()),
                                static_cast<unsigned char>(c.blue())};
  colors->InsertNextTypedTuple(rgb);
}

}  // namespace

void CloudView::setOverlays(const std::vector<BoxOverlay>& boxes) {
  auto pts = vtkSmartPointer<vtkPoints>::New();
  auto cells = vtkSmartPointer<vtkCellArray>::New();
  auto colors = vtkSmartPointer<vtkUnsignedCharArray>::New();
  colors->SetNumberOfComponents(3);
  for (const BoxOverlay& o : boxes) {
    const float c = std::cos(o.box.yaw), sn = std::sin(o.box.yaw);
    Eigen::Vector3f corner[8];
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3f h(k & 1 ? 0.5f : -0.5f, k & 2 ? 0.5f : -0.5f, k & 4 ? 0.5f : -0.5f);
      const Eigen::Vector3f l = h.cwiseProduct(o.box.size);
      corner[k] = o.box.center + Eigen::Vector3f(c * l.x() - sn * l.y(), sn * l.x() + c * l.y(), l.z());
    }
    for (int k = 0; k < 8; ++k)
      for (int bit : {1, 2, 4})
        if (!(k & bit)) addLine(pts, cells, colors, corner[k], corner[k | bit], o.color);
    if (o.front.norm() > 1e-6f) {  // from the top's centre out past the front side, with a head
      const Eigen::Vector3f u(o.front.normalized().x(), o.front.normalized().y(), 0);
      const Eigen::Vector3f from = o.box.center + Eigen::Vector3f(0, 0, 0.5f * o.box.size.z());
      const float len = 0.5f * std::max(o.box.size.x(), o.box.size.y()) + 0.25f, head = 0.12f;
      const Eigen::Vector3f to = from + len * u, side(-u.y(), u.x(), 0);
      addLine(pts, cells, colors, from, to, o.color);
      addLine(pts, cells, colors, to, to - head * u + 0.5f * head * side, o.color);
      addLine(pts, cells, colors, to, to - head * u - 0.5f * head * side, o.color);
    }
  }
  overlay_poly_->Initialize();
  overlay_poly_->SetPoints(pts);
  overlay_poly_->SetLines(cells);
  overlay_poly_->GetCellData()->SetScalars(colors);
  overlay_poly_->Modified();
  overlay_actor_->SetVisibility(!boxes.empty());
}

void CloudView::setArrow(const Eigen::Vector3f& from, const Eigen::Vector3f& to, const QColor& color) {
  auto pts = vtkSmartPointer<vtkPoints>::New();
  auto cells = vtkSmartPointer<vtkCellArray>::New();
  auto colors = vtkSmartPointer<vtkUnsignedCharArray>::New();
  colors->SetNumberOfComponents(3);
  addLine(pts, cells, colors, from, to, color);
  const Eigen::Vector3f d = to - from;
  const float len = d.norm();
  if (len > 1e-6f) {
    const Eigen::Vector3f u = d / len;
    Eigen::Vector3f side = u.cross(Eigen::Vector3f::UnitZ());
    if (side.norm() < 1e-3f) side = Eigen::Vector3f::UnitX();
    side.normalize();
    const float head = 0.25f * len;
    addLine(pts, cells, colors, to, to - head * u + 0.5f * head * side, color);
    addLine(pts, cells, colors, to, to - head * u - 0.5f * head * side, color);
  }
  arrow_poly_->Initialize();
  arrow_poly_->SetPoints(pts);
  arrow_poly_->SetLines(cells);
  arrow_poly_->GetCellData()->SetScalars(colors);
  arrow_poly_->Modified();
  arrow_actor_->VisibilityOn();
}

void CloudView::clearArrow() {
  arrow_actor_->VisibilityOff();
}

void CloudView::setLabels(const std::vector<TextLabel>& labels) {
  for (auto& a : labels_) renderer_->RemoveViewProp(a);
  labels_.clear();
  label_chars_.clear();
  for (const TextLabel& l : labels) {
    auto a = vtkSmartPointer<vtkBillboardTextActor3D>::New();
    const QByteArray utf8 = l.text.toUtf8();
    a->SetInput(utf8.constData());
    a->SetPosition(double(l.at.x()), double(l.at.y()), double(l.at.z()));
    vtkTextProperty* tp = a->GetTextProperty();
    tp->SetFontSize(15);
    tp->SetBold(true);
    tp->SetColor(l.color.redF(), l.color.greenF(), l.color.blueF());
    tp->SetBackgroundColor(0.08, 0.08, 0.10);
    tp->SetBackgroundOpacity(0.65);
    tp->SetJustificationToCentered();
    a->SetPickable(false);
    renderer_->AddViewProp(a);
    labels_.push_back(a);
    label_chars_.push_back(int(l.text.size()));
  }
  refresh();
}

QPoint CloudView::labelOffset(std::size_t k) const {
  auto* a = k < labels_.size() ? vtkBillboardTextActor3D::SafeDownCast(labels_[k]) : nullptr;
  if (!a) return {};
  const int* o = a->GetDisplayOffset();
  return QPoint(o[0], o[1]);
}

std::vector<QPoint> layoutLabelBoxes(const std::vector<LabelBox>& labels, int width, int height, double line) {
  // From the bottom of the screen up: a label that meets one placed before goes up a line until it
  // meets none; one whose anchor is in the view but whose text runs past its left or right edge
  // comes back inside (one of a piece out of view stays out).
  std::vector<std::size_t> order(labels.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return labels[a].y < labels[b].y; });
  std::vector<LabelBox> placed;
  std::vector<QPoint> offsets(labels.size());
  for (std::size_t k : order) {
    LabelBox b = labels[k];
    if (b.x >= 0 && b.x <= width && b.y >= 0 && b.y <= height)
      b.x = std::clamp(b.x, 0.5 * b.w + 2.0, std::max(0.5 * b.w + 2.0, double(width) - 0.5 * b.w - 2.0));
    for (bool moved = true; moved;) {
      moved = false;
      for (const LabelBox& o : placed)
        if (std::abs(o.x - b.x) < 0.5 * (o.w + b.w) && std::abs(o.y - b.y) < line) b.y = o.y + line, moved = true;
    }
    placed.push_back(b);
    offsets[k] = QPoint(int(std::lround(b.x - labels[k].x)), int(std::lround(b.y - labels[k].y)));
  }
  return offsets;
}

void CloudView::layoutLabels() {
  // Each label's box on the screen: 15 px bold text is about 9.3 px a character and 22 px a line.
  const int* size = renderer_->GetSize();
  if (labels_.empty() || !size || size[0] <= 0) return;
  std::vector<LabelBox> boxes;
  for (std::size_t k = 0; k < labels_.size(); ++k) {
    double p[3];
    vtkBillboardTextActor3D::SafeDownCast(labels_[k])->GetPosition(p);
    renderer_->SetWorldPoint(p[0], p[1], p[2], 1.0);
    renderer_->WorldToDisplay();
    const double* d = renderer_->GetDisplayPoint();
    boxes.push_back({d[0], d[1], 9.3 * double(k < label_chars_.size() ? label_chars_[k] : 10) + 10.0});
  }
  const std::vector<QPoint> offsets = layoutLabelBoxes(boxes, size[0], size[1], 22.0);
  for (std::size_t k = 0; k < labels_.size(); ++k)
    vtkBillboardTextActor3D::SafeDownCast(labels_[k])->SetDisplayOffset(offsets[k].x(), offsets[k].y());
}

void CloudView::refresh() {
  // One render on the next turn of the event loop, however many changes come before it: the
  // caller does not wait for the frame, and a burst of changes costs one frame.
  if (render_pending_) return;
  render_pending_ = true;
  // A short delay lets the event loop run what is due (input, timers) between the caller and the frame.
  QTimer::singleShot(10, this, [this] {
    render_pending_ = false;
    QElapsedTimer t;
    t.start();
    renderWindow()->Render();
    last_frame_ms_ = double(t.nsecsElapsed()) / 1e6;
    // Adapt the point budget to the frame time (see rebuild()).
    if (last_frame_ms_ < kFastFrameMs && shown_ < finite_ && budget_ < kMaxBudget) {
      budget_ *= 2;
      rebuild();
      refresh();  // the next, more detailed frame on the next turn
    } else if (last_frame_ms_ > kSlowFrameMs && budget_ > kMinBudget) {
      budget_ = std::max(kMinBudget, budget_ / 2);
      if (shown_ > budget_) {
        rebuild();
        refresh();
      }
    }
  });
}

int CloudView::pickPoint(const QPoint& pos) {
  if (shown_ == 0) return -1;
  auto picker = vtkSmartPointer<vtkPointPicker>::New();
  picker->SetTolerance(0.005);
  const double ratio = devicePixelRatioF();
  const double x = pos.x() * ratio, y = (height() - pos.y() - 1) * ratio;
  if (!picker->Pick(x, y, 0, renderer_)) return -1;
  const vtkIdType id = picker->GetPointId();
  if (picker->GetDataSet() != poly_.Get() || id < 0 || std::size_t(id) >= shown_index_.size()) return -1;
  return shown_index_[std::size_t(id)];
}

void CloudView::showEvent(QShowEvent* event) {
  QVTKOpenGLNativeWidget::showEvent(event);
  if (warmed_up_) return;
  warmed_up_ = true;
  // The first frame with points compiles the point shaders (~60 ms with a software renderer): do
  // it once at start-up, with one point, instead of in the first load's frame.
  QTimer::singleShot(0, this, [this] {
    if (shown_ > 0) return;  // a cloud came first: its frame compiles them
    Cloud one;
    one.points = {Eigen::Vector3f::Zero()};
    one.width = 1;
    setCloud(one);  // one point at the origin, drawn for one frame
    renderWindow()->Render();
    clear();
  });
}

void CloudView::mousePressEvent(QMouseEvent* event) {
  press_pos_ = event->pos();
  QVTKOpenGLNativeWidget::mousePressEvent(event);
}

void CloudView::mouseReleaseEvent(QMouseEvent* event) {
  QVTKOpenGLNativeWidget::mouseReleaseEvent(event);
  if (event->button() == Qt::LeftButton && (event->pos() - press_pos_).manhattanLength() <= 3)
    emit pointPicked(pickPoint(event->pos()));
}

QImage CloudView::renderImage() {
  render_pending_ = false;
  renderWindow()->Render();
  return grabFramebuffer();
}

}  // namespace fg::ui
