#include "cloud_view.h"

#include <algorithm>
#include <cmath>

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkUnsignedCharArray.h>

namespace fg::ui {

void heightColor(float t, unsigned char rgb[3]) {
  // A short viridis-like ramp, linearly interpolated.
  static const float kStops[6][3] = {{68, 1, 84},    {59, 82, 139},  {33, 145, 140},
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
}

CloudView::~CloudView() = default;

void CloudView::setCloud(const Cloud& cloud) {
  auto pts = vtkSmartPointer<vtkPoints>::New();
  pts->SetDataTypeToFloat();
  pts->Allocate(vtkIdType(cloud.size()));
  z_.clear();
  rgb_.clear();
  lo_ = Eigen::Vector3f::Constant(1e30f);
  hi_ = -lo_;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.points[i];
    if (!p.allFinite()) continue;
    pts->InsertNextPoint(p.x(), p.y(), p.z());
    z_.push_back(p.z());
    if (cloud.hasColor()) rgb_.push_back(cloud.rgb[i]);
    lo_ = lo_.cwiseMin(p);
    hi_ = hi_.cwiseMax(p);
  }
  shown_ = z_.size();
  auto verts = vtkSmartPointer<vtkCellArray>::New();
  verts->AllocateExact(vtkIdType(shown_), vtkIdType(shown_));
  for (vtkIdType i = 0; i < vtkIdType(shown_); ++i) verts->InsertNextCell(1, &i);
  poly_->Initialize();
  poly_->SetPoints(pts);
  poly_->SetVerts(verts);
  if (mode_ == ColorMode::Rgb && rgb_.empty()) mode_ = ColorMode::Height;
  updateColors();
  actor_->SetVisibility(shown_ > 0);
}

void CloudView::clear() {
  poly_->Initialize();
  z_.clear();
  rgb_.clear();
  shown_ = 0;
  actor_->VisibilityOff();
  renderWindow()->Render();
}

void CloudView::setColorMode(ColorMode mode) {
  mode_ = (mode == ColorMode::Rgb && rgb_.empty()) ? ColorMode::Height : mode;
  updateColors();
  renderWindow()->Render();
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
    if (mode_ == ColorMode::Rgb) {
      c[0] = static_cast<unsigned char>(rgb_[i] >> 16);
      c[1] = static_cast<unsigned char>(rgb_[i] >> 8);
      c[2] = static_cast<unsigned char>(rgb_[i]);
    } else {
      heightColor((z_[i] - zlo) / (zhi - zlo), c);
    }
    colors->SetTypedTuple(vtkIdType(i), c);
  }
  poly_->GetPointData()->SetScalars(colors);
  poly_->Modified();
}

void CloudView::setCameraPreset(Preset preset) {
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
      renderWindow()->Render();
      return;
    }
    case Preset::Perspective:
      cam->SetPosition(c.x() - 6, c.y() - 8, c.z() + 6);
      cam->SetViewUp(0, 0, 1);
      break;
  }
  renderer_->ResetCamera();
  cam->Zoom(1.6);  // ResetCamera fits the bounding sphere; the cloud fills the view better closer
  renderer_->ResetCameraClippingRange();
  renderWindow()->Render();
}

QImage CloudView::renderImage() {
  renderWindow()->Render();
  return grabFramebuffer();
}

}  // namespace fg::ui
