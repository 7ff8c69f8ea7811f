// Helpers shared by the readers and writers (not installed).
#pragma once

#include <string>

#include "furnigraph/cloud.h"
#include "furnigraph/io.h"

namespace fg::detail {

/// Reads a whole regular file; InputError for a missing file, a directory, an unreadable or
/// empty file, or one far larger than `options.max_points` could need.
std::string readWholeFile(const std::string& path, const LoadOptions& options);

/// Checks what every reader guarantees: no infinite coordinate, enough finite points, the grid
/// size matches, colour/label arrays are empty or full.
void validateLoaded(const std::string& path, const Cloud& cloud, const LoadOptions& options);

/// OutputError when the cloud cannot be written consistently (grid size, array sizes).
void checkSavable(const Cloud& cloud, const std::string& path);

std::string lowerExtension(const std::string& path);

}  // namespace fg::detail
