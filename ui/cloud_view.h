// CloudView: the VTK 3D view of a point cloud inside Qt (QVTKOpenGLNativeWidget).
#pragma once

#include <memory>

#include <QVTKOpenGLNativeWidget.h>
#include <vtkSmartPointer.h>
#include <QColor>
#include <QImage>
#include <QPoint>

#include "furnigraph/cloud.h"
#include "furnigraph/components.h"

class vtkActor;
class vtkProp;
class vtkRenderer;
class vtkPolyData;

namespace fg::ui {

enum class ColorMode { Height, Rgb, Custom };

/// A wireframe box drawn over the cloud (components' oriented boxes, detections).
struct BoxOverlay {
  OrientedBox box;
  QColor color;
  float width = 1.5f;
  /// Non-zero: the direction the piece's front faces (xy), drawn as an arrow from the top's centre.
  Eigen::Vector2f front = Eigen::Vector2f::Zero();
};

/// A text drawn in the 3D scene, facing the camera (detections' labels).
/// A label's box on the screen: its anchor (x, y from the bottom left [px]) and width [px].
struct LabelBox {
  double x = 0, y = 0, w = 0;
};
/// Where labels go so that none overlaps another (boxes `line` px high) and none whose anchor is
/// in the width x height view runs past its edge: each one's offset from its anchor [px].
std::vector<QPoint> layoutLabelBoxes(const std::vector<LabelBox>& labels, int width, int height, double line);

struct TextLabel {
  Eigen::Vector3f at = Eigen::Vector3f::Zero();
  QString text;
  QColor color = Qt::white;
};

/// The finite points of a cloud as the view draws them (prepare() it on a worker thread for big clouds).
struct PreparedCloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<int> index;          ///< each point's index in its cloud
  std::vector<std::uint32_t> rgb;  ///< empty without colour
  Eigen::Vector3f lo = Eigen::Vector3f::Zero(), hi = Eigen::Vector3f::Zero();
};

class CloudView : public QVTKOpenGLNativeWidget {
  Q_OBJECT
 public:
  explicit CloudView(QWidget* parent = nullptr);
  ~CloudView() override;

  /// Shows `cloud` (its finite points). The camera stays; setCameraPreset frames the cloud.
  void setCloud(const Cloud& cloud);
  /// The same for a cloud prepared (thread-safe, pure) off the GUI thread: setPrepared is O(budget).
  static std::shared_ptr<const PreparedCloud> prepare(const Cloud& cloud);
  void setPrepared(std::shared_ptr<const PreparedCloud> cloud);
  /// One colour (0xRRGGBB) per point of the cloud last given to setCloud; switches to ColorMode::Custom.
  void setCustomColors(const std::vector<std::uint32_t>& rgb);
  /// Boxes and an arrow (the front direction) over the cloud; empty: none.
  void setOverlays(const std::vector<BoxOverlay>& boxes);
  void setArrow(const Eigen::Vector3f& from, const Eigen::Vector3f& to, const QColor& color);
  void clearArrow();
  void setLabels(const std::vector<TextLabel>& labels);
  std::size_t labelCount() const { return labels_.size(); }
  /// Lays the labels out on the screen (no overlaps, inside the view); runs before every frame.
  void layoutLabels();
  /// Label `k`'s shift on the screen from its anchor [px] (layoutLabels; tests).
  QPoint labelOffset(std::size_t k) const;
  /// Renders on the next turn of the event loop (once for any number of calls before it).
  void refresh();
  void clear();
  void setColorMode(ColorMode mode);
  /// The sensor's pose in the frame of the shown points (for Preset::Sensor).
  void setSensorPose(const Pose& pose) { sensor_ = pose; }
  ColorMode colorMode() const { return mode_; }
  std::size_t shownPoints() const { return shown_; }
  /// Finite points of the cloud last given to setCloud (shownPoints() is fewer above the budget).
  std::size_t finitePoints() const { return finite_; }
  /// At most this many points are drawn (every k-th finite point above it). It adapts to the frame
  /// time: doubled after a frame faster than kFastFrameMs, halved after one slower than kSlowFrameMs.
  void setPointBudget(std::size_t points) { budget_ = points; }
  std::size_t pointBudget() const { return budget_; }
  double lastFrameMs() const { return last_frame_ms_; }
  static constexpr double kFastFrameMs = 25.0, kSlowFrameMs = 150.0;
  static constexpr std::size_t kMinBudget = 30000, kMaxBudget = 16000000;

  enum class Preset { Perspective, Top, Front, Side, Sensor };
  /// Frames the cloud from a preset direction; `zoom` > 1 comes closer than the bounding sphere.
  void setCameraPreset(Preset preset, double zoom = 1.6);
  /// Frames a sphere (`center`, `radius` [m]): the camera looks at it from where it looks now, as
  /// near as the sphere fills the view.
  void frameSphere(const Eigen::Vector3f& center, float radius);
  /// The camera's focal point (tests).
  Eigen::Vector3f focalPoint() const;

  /// Renders now and returns the frame (for --screenshot and tests).
  QImage renderImage();
  /// The input index (into the cloud given to setCloud) of the shown point nearest to the pixel
  /// (widget coordinates), -1 if none is within a few pixels.
  int pickPoint(const QPoint& pos);

 signals:
  /// A click (press and release without dragging) picked this point (index into the cloud given
  /// to setCloud), or -1 for a click on the background.
  void pointPicked(int index);

 protected:
  void mousePressEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void showEvent(QShowEvent* event) override;

 private:
  void updateColors();
  void rebuild();  ///< the drawn points from src_* and the budget

  vtkSmartPointer<vtkRenderer> renderer_;
  vtkSmartPointer<vtkPolyData> poly_;
  vtkSmartPointer<vtkActor> actor_;
  vtkSmartPointer<vtkPolyData> overlay_poly_;
  vtkSmartPointer<vtkActor> overlay_actor_;
  vtkSmartPointer<vtkPolyData> arrow_poly_;
  vtkSmartPointer<vtkActor> arrow_actor_;
  std::vector<vtkSmartPointer<vtkProp>> labels_;
  std::vector<int> label_chars_;       ///< each label's length in characters (its width on the screen)
  std::vector<int> shown_index_;       // per shown point, its index in the input cloud
  std::vector<std::uint32_t> custom_;  // per shown point, ColorMode::Custom
  QPoint press_pos_;
  bool render_pending_ = false;
  bool warmed_up_ = false;
  std::size_t finite_ = 0;
  std::size_t budget_ = 40000;  // a software renderer draws this in ~50 ms at 1600x1000; a GPU doubles it every frame
  double last_frame_ms_ = 0;
  std::size_t stride_ = 1;  // every stride_-th finite point is drawn
  std::shared_ptr<const PreparedCloud> src_ = std::make_shared<const PreparedCloud>();  // what setCloud gave
  std::vector<std::uint32_t> src_custom_;  // per point of src_, ColorMode::Custom
  std::vector<float> z_;                   // per shown point, for height colouring
  std::vector<std::uint32_t> rgb_;         // per shown point, empty without colour
  ColorMode mode_ = ColorMode::Height;
  std::size_t shown_ = 0;
  Eigen::Vector3f lo_ = Eigen::Vector3f::Zero(), hi_ = Eigen::Vector3f::Ones();
  Pose sensor_;
};

/// Height colour ramp (perceptually ordered, blue -> yellow) for t in [0, 1].
void heightColor(float t, unsigned char rgb[3]);

}  // namespace fg::ui
