// CloudView: the VTK 3D view of a point cloud inside Qt (QVTKOpenGLNativeWidget).
#pragma once

#include <QImage>
#include <QVTKOpenGLNativeWidget.h>
#include <vtkSmartPointer.h>

#include "furnigraph/cloud.h"

class vtkActor;
class vtkRenderer;
class vtkPolyData;

namespace fg::ui {

enum class ColorMode { Height, Rgb };

class CloudView : public QVTKOpenGLNativeWidget {
  Q_OBJECT
 public:
  explicit CloudView(QWidget* parent = nullptr);
  ~CloudView() override;

  /// Shows `cloud` (its finite points) and resets the camera.
  void setCloud(const Cloud& cloud);
  void clear();
  void setColorMode(ColorMode mode);
  /// The sensor's pose in the frame of the shown points (for Preset::Sensor).
  void setSensorPose(const Pose& pose) { sensor_ = pose; }
  ColorMode colorMode() const { return mode_; }
  std::size_t shownPoints() const { return shown_; }

  enum class Preset { Perspective, Top, Front, Side, Sensor };
  void setCameraPreset(Preset preset);

  /// Renders now and returns the frame (for --screenshot and tests).
  QImage renderImage();

 private:
  void updateColors();

  vtkSmartPointer<vtkRenderer> renderer_;
  vtkSmartPointer<vtkPolyData> poly_;
  vtkSmartPointer<vtkActor> actor_;
  std::vector<float> z_;               // per shown point, for height colouring
  std::vector<std::uint32_t> rgb_;     // per shown point, empty without colour
  ColorMode mode_ = ColorMode::Height;
  std::size_t shown_ = 0;
  Eigen::Vector3f lo_ = Eigen::Vector3f::Zero(), hi_ = Eigen::Vector3f::Ones();
  Pose sensor_;
};

/// Height colour ramp (perceptually ordered, blue -> yellow) for t in [0, 1].
void heightColor(float t, unsigned char rgb[3]);

}  // namespace fg::ui
