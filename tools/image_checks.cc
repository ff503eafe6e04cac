#include "tools/image_checks.h"

namespace camnav::tools {

std::optional<std::string> SizeMismatch(const cv::Mat& image, const Intrinsics& k,
                                        const std::string& what) {
  if (image.cols == k.width && image.rows == k.height) return std::nullopt;
  return what + " is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
         " but its intrinsics say " + std::to_string(k.width) + "x" + std::to_string(k.height);
}

}  // namespace camnav::tools
