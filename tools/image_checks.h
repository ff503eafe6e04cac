// Checks shared by the commands that take images with intrinsics.
#pragma once

#include <optional>
#include <string>

#include <opencv2/core/mat.hpp>

#include "core/geometry/camera.h"

namespace camnav::tools {

// Empty when `image` has the size `intrinsics` describe; otherwise the message, naming `what`.
std::optional<std::string> SizeMismatch(const cv::Mat& image, const Intrinsics& intrinsics,
                                        const std::string& what);

}  // namespace camnav::tools
