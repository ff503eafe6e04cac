#include "core/features/patch_refine.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include <Eigen/Dense>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

namespace camnav {
namespace {

// The pixel in `fine` that corresponds to `at_coarse` in `coarse`, starting from `at_fine`, with
// `fine_from_coarse` the local affine map of pixel offsets. nullopt when the patches do not align.
std::optional<Eigen::Vector2d> AlignPatch(const cv::Mat& coarse, const Eigen::Vector2d& at_coarse,
                                          const cv::Mat& fine, const Eigen::Vector2d& at_fine,
                                          const Eigen::Matrix2d& fine_from_coarse,
                                          const PatchRefineOptions& options) {
  // The fine view is warped into a patch a few pixels wider than the template, so that the
  // alignment can move within it.
  const int margin = static_cast<int>(std::ceil(options.max_shift_px)) + 2;
  const int radius = options.radius_px, wide = radius + margin;
  if (at_coarse.x() < wide + 1 || at_coarse.y() < wide + 1 ||
      at_coarse.x() > coarse.cols - wide - 2 || at_coarse.y() > coarse.rows - wide - 2) {
    return std::nullopt;
  }
  cv::Mat templ;
  cv::getRectSubPix(
      coarse, cv::Size(2 * radius + 1, 2 * radius + 1),
      cv::Point2f(static_cast<float>(at_coarse.x()), static_cast<float>(at_coarse.y())), templ,
      CV_32F);
  // The fine view's footprint of the wide patch, with room for the blur.
  const double reach_px = wide * fine_from_coarse.cwiseAbs().rowwise().sum().maxCoeff();
  const int reach = static_cast<int>(std::ceil(reach_px)) + 6;
  const cv::Rect box(static_cast<int>(std::floor(at_fine.x())) - reach,
                     static_cast<int>(std::floor(at_fine.y())) - reach, 2 * reach + 1,
                     2 * reach + 1);
  if ((box & cv::Rect(0, 0, fine.cols, fine.rows)) != box) return std::nullopt;
  cv::Mat region;
  fine(box).convertTo(region, CV_32F);
  // Fine pixels per coarse pixel: blurred so that one coarse pixel's worth of it is one sample
  // (0.8 sqrt(s^2 - 1), as ASIFT before subsampling).
  const double scale = std::sqrt(std::abs(fine_from_coarse.determinant()));
  if (scale > 1.1) {
    const double sigma = 0.8 * std::sqrt(scale * scale - 1.0);
    cv::GaussianBlur(region, region, cv::Size(0, 0), sigma, sigma);
  }
  // wide_patch(u) = region(at_fine - box.tl + A (u - (wide, wide))).
  const Eigen::Vector2d offset =
      at_fine - Eigen::Vector2d(box.x, box.y) - fine_from_coarse * Eigen::Vector2d(wide, wide);
  const cv::Mat region_from_patch =
      (cv::Mat_<double>(2, 3) << fine_from_coarse(0, 0), fine_from_coarse(0, 1), offset.x(),
       fine_from_coarse(1, 0), fine_from_coarse(1, 1), offset.y());
  cv::Mat wide_patch;
  cv::warpAffine(region, wide_patch, region_from_patch, cv::Size(2 * wide + 1, 2 * wide + 1),
                 cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
  // templ(x) ~ wide_patch(W x); W starts as the shift that puts the two centres together.
  cv::Mat w = (cv::Mat_<float>(2, 3) << 1, 0, margin, 0, 1, margin);
  double correlation = 0.0;
  try {
    correlation = cv::findTransformECC(
        templ, wide_patch, w, cv::MOTION_AFFINE,
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-4), cv::noArray(),
        1);
  } catch (const cv::Exception&) {
    return std::nullopt;  // did not converge
  }
  if (!(correlation >= options.min_correlation)) return std::nullopt;
  cv::Mat w64;
  w.convertTo(w64, CV_64F);
  Eigen::Matrix<double, 2, 3> warp;
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 3; ++c) warp(r, c) = w64.at<double>(r, c);
  }
  // Where the template's centre lands, against where it started (coarse pixels).
  const Eigen::Vector2d shift =
      warp * Eigen::Vector3d(radius, radius, 1.0) - Eigen::Vector2d(wide, wide);
  if (!std::isfinite(shift.x()) || !std::isfinite(shift.y()) ||
      shift.norm() > options.max_shift_px) {
    return std::nullopt;
  }
  return at_fine + fine_from_coarse * shift;
}

}  // namespace

std::optional<std::string> PatchRefineOptions::Check() const {
  if (radius_px < 2 || radius_px > 32) return "radius_px must be in [2, 32]";
  if (neighbours < 3 || neighbours > 100) return "neighbours must be in [3, 100]";
  if (!(min_correlation > 0 && min_correlation <= 1)) return "min_correlation must be in (0, 1]";
  if (!(max_shift_px > 0 && max_shift_px <= 10)) return "max_shift_px must be in (0, 10]";
  return std::nullopt;
}

PatchRefineResult RefineMatchesByPatches(const cv::Mat& image1, const cv::Mat& image2,
                                         const std::vector<bool>& use,
                                         std::vector<Eigen::Vector2d>& pixels1,
                                         std::vector<Eigen::Vector2d>& pixels2,
                                         const PatchRefineOptions& options) {
  PatchRefineResult out;
  if (options.Check() || image1.empty() || image2.empty() || image1.channels() != 1 ||
      image2.channels() != 1 || pixels1.size() != pixels2.size() || use.size() != pixels1.size()) {
    return out;
  }
  std::vector<size_t> used;
  for (size_t i = 0; i < use.size(); ++i) {
    if (use[i]) used.push_back(i);
  }
  // Every match is refined from the pixels as they came, not from its neighbours' refined ones.
  const std::vector<Eigen::Vector2d> from1 = pixels1, from2 = pixels2;
  if (used.size() < 4) return out;
  const size_t k = std::min(static_cast<size_t>(options.neighbours), used.size() - 1);
  std::vector<std::pair<double, size_t>> near;
  for (size_t i : used) {
    near.clear();
    for (size_t j : used) {
      if (j != i) near.emplace_back((from1[j] - from1[i]).squaredNorm(), j);
    }
    std::partial_sort(near.begin(), near.begin() + static_cast<long>(k), near.end());
    // The affine map of offsets from image 1 to image 2 around the match, by least squares.
    Eigen::MatrixXd offsets1(static_cast<long>(k), 2), offsets2(static_cast<long>(k), 2);
    for (size_t n = 0; n < k; ++n) {
      offsets1.row(static_cast<long>(n)) = (from1[near[n].second] - from1[i]).transpose();
      offsets2.row(static_cast<long>(n)) = (from2[near[n].second] - from2[i]).transpose();
    }
    const Eigen::Matrix2d two_from_one = offsets1.colPivHouseholderQr().solve(offsets2).transpose();
    const double det = two_from_one.determinant();
    // A mirrored or degenerate fit (neighbours on a line, or across a depth edge): left alone.
    if (!(det > 0.05 && det < 20.0)) continue;
    ++out.tried;
    if (det <= 1.0) {  // image 2 is the coarser view here: the pixel in image 1 moves
      if (auto moved =
              AlignPatch(image2, from2[i], image1, from1[i], two_from_one.inverse(), options)) {
        pixels1[i] = *moved;
        ++out.moved;
      }
    } else if (auto moved = AlignPatch(image1, from1[i], image2, from2[i], two_from_one, options)) {
      pixels2[i] = *moved;
      ++out.moved;
    }
  }
  return out;
}

}  // namespace camnav
