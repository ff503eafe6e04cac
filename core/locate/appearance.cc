#include "core/locate/appearance.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace camnav {

double WarpedNcc(const cv::Mat& camera, const cv::Mat& phone_from_camera,
                 const std::vector<cv::Point2f>& region_in_camera, const cv::Mat& phone) {
  if (camera.empty() || phone.empty() || region_in_camera.size() < 3) return -1;
  std::vector<cv::Point2f> in_phone;
  cv::perspectiveTransform(region_in_camera, in_phone, phone_from_camera);
  cv::Mat warped;
  cv::warpPerspective(camera, warped, phone_from_camera, phone.size(), cv::INTER_LINEAR,
                      cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat mask = cv::Mat::zeros(phone.size(), CV_8UC1);
  std::vector<cv::Point> polygon;
  for (const auto& q : in_phone) {
    if (!(std::abs(q.x) < 1e6f && std::abs(q.y) < 1e6f)) return -1;  // behind or at infinity
    polygon.emplace_back(cvRound(q.x), cvRound(q.y));
  }
  cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{polygon}, cv::Scalar(255));
  // Only where the camera's frame covers the region too.
  cv::Mat covered;
  cv::warpPerspective(cv::Mat(camera.size(), CV_8UC1, cv::Scalar(255)), covered, phone_from_camera,
                      phone.size(), cv::INTER_NEAREST);
  mask &= covered;
  if (cv::countNonZero(mask) < 200) return -1;
  // Blurred, so that the two sampling grids do not count.
  cv::Mat a, c;
  cv::GaussianBlur(phone, a, cv::Size(0, 0), 2.0);
  cv::GaussianBlur(warped, c, cv::Size(0, 0), 2.0);
  cv::Mat af, cf;
  a.convertTo(af, CV_64F);
  c.convertTo(cf, CV_64F);
  cv::Scalar ma, sa, mc, sc;
  cv::meanStdDev(af, ma, sa, mask);
  cv::meanStdDev(cf, mc, sc, mask);
  if (sa[0] < 1e-6 || sc[0] < 1e-6) return -1;
  cv::Mat prod = (af - ma[0]).mul(cf - mc[0]);
  const double cov = cv::mean(prod, mask)[0];
  return cov / (sa[0] * sc[0]);
}

}  // namespace camnav
