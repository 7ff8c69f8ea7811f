// Progress and cancellation for long work (CloudCompare-style, no Qt in core).
#pragma once

#include <string_view>

#include "furnigraph/error.h"

namespace fg {

/// Long operations take a `Progress*` (may be null). They call update() now and then and
/// throw CancelledError as soon as cancelled() returns true. Implementations must be
/// thread-safe: the GUI runs core work on a worker thread.
class Progress {
 public:
  virtual ~Progress() = default;
  /// `fraction` in [0, 1] of the whole operation; `stage` names what is being done.
  virtual void update(double fraction, std::string_view stage) { (void)fraction, (void)stage; }
  virtual bool cancelled() const { return false; }
};

/// Reports progress and throws CancelledError when cancelled. Safe with a null pointer.
inline void reportProgress(Progress* progress, double fraction, std::string_view stage) {
  if (!progress) return;
  if (progress->cancelled()) throw CancelledError();
  progress->update(fraction, stage);
}

}  // namespace fg
