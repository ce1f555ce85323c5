// The per-joint error chart of mocap-eval (after Fig. 9 of the paper), drawn with OpenCV.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "mocap/eval/evaluate.h"
#include "mocap/io/file_util.h"
#include "mocap/io/image_io.h"

namespace mocap {

namespace {

const cv::Scalar kErrorColour(180, 119, 31);      // blue (BGR)
const cv::Scalar kCorrectedColour(14, 127, 255);  // orange
const cv::Scalar kInk(40, 40, 40);
const cv::Scalar kGrid(225, 225, 225);

// A step of 1, 2 or 5 times a power of ten giving at most ~8 ticks up to `top`.
double NiceStep(double top) {
  const double raw = top / 8.0;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * power >= raw) return m * power;
  }
  return 10.0 * power;
}

void DashedLine(cv::Mat* image, cv::Point a, cv::Point b, const cv::Scalar& colour) {
  const int length = b.x - a.x;
  for (int x = 0; x < length; x += 12) {
    cv::line(*image, {a.x + x, a.y}, {a.x + std::min(x + 7, length), a.y}, colour, 2, cv::LINE_AA);
  }
}

// Text turned 90 degrees (reading upwards), centred on anchor.x with its end at anchor.y, so
// that labels hang below the axis.
void VerticalText(cv::Mat* image, const std::string& text, cv::Point anchor, double scale) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline);
  cv::Mat label(size.height + baseline + 4, size.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(label, text, {2, size.height + 1}, cv::FONT_HERSHEY_SIMPLEX, scale, kInk, 1,
              cv::LINE_AA);
  cv::Mat turned;
  cv::rotate(label, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int x = anchor.x - turned.cols / 2;
  const int y = anchor.y;
  const cv::Rect target =
      cv::Rect(x, y, turned.cols, turned.rows) & cv::Rect(0, 0, image->cols, image->rows);
  if (target.area() == 0) return;
  cv::Mat region = (*image)(target);
  cv::min(region, turned(cv::Rect(target.x - x, target.y - y, target.width, target.height)),
          region);
}

}  // namespace

Status WriteErrorChart(const EvalReport& report, const std::string& png_path) {
  const int num_joints = static_cast<int>(report.joint_names.size());
  if (num_joints == 0 || report.per_joint_mm.size() != report.joint_names.size() ||
      report.per_joint_offset_corrected_mm.size() != report.joint_names.size()) {
    return Status::Error(png_path + ": nothing to chart (empty report)");
  }
  const int width = 1000, height = 560;
  const int left = 80, right = 24, top = 64, bottom = 130;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int plot_w = width - left - right, plot_h = height - top - bottom;
  double max_value = 1.0;
  for (int j = 0; j < num_joints; ++j) {
    max_value =
        std::max({max_value, report.per_joint_mm[j], report.per_joint_offset_corrected_mm[j]});
  }
  const double step = NiceStep(1.1 * max_value);
  const double y_top = step * std::ceil(1.1 * max_value / step);
  auto y_of = [&](double value) {
    return top + plot_h - static_cast<int>(std::lround(plot_h * value / y_top));
  };

  // Grid and y axis.
  for (double v = 0; v <= y_top + 1e-9; v += step) {
    const int y = y_of(v);
    cv::line(image, {left, y}, {left + plot_w, y}, kGrid, 1);
    char tick[32];
    std::snprintf(tick, sizeof(tick), step < 1 ? "%.1f" : "%.0f", v);
    int baseline = 0;
    const cv::Size size = cv::getTextSize(tick, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &baseline);
    cv::putText(image, tick, {left - 8 - size.width, y + size.height / 2}, cv::FONT_HERSHEY_SIMPLEX,
                0.45, kInk, 1, cv::LINE_AA);
  }
  cv::line(image, {left, top}, {left, top + plot_h}, kInk, 1);
  cv::line(image, {left, top + plot_h}, {left + plot_w, top + plot_h}, kInk, 1);
  VerticalText(&image, "error (mm)", {22, top + plot_h / 2 - 40}, 0.5);

  // Bars: error and offset-corrected error per joint.
  const double group = static_cast<double>(plot_w) / num_joints;
  const int bar = std::max(2, static_cast<int>(group * 0.34));
  for (int j = 0; j < num_joints; ++j) {
    const int centre = left + static_cast<int>(group * (j + 0.5));
    cv::rectangle(image, cv::Point(centre - bar, y_of(report.per_joint_mm[j])),
                  cv::Point(centre - 1, top + plot_h), kErrorColour, cv::FILLED);
    cv::rectangle(image, cv::Point(centre + 1, y_of(report.per_joint_offset_corrected_mm[j])),
                  cv::Point(centre + bar, top + plot_h), kCorrectedColour, cv::FILLED);
    VerticalText(&image, report.joint_names[j], {centre, top + plot_h + 6}, 0.45);
  }
  DashedLine(&image, {left, y_of(report.mpjpe_mm)}, {left + plot_w, y_of(report.mpjpe_mm)},
             kErrorColour);
  DashedLine(&image, {left, y_of(report.mpjpe_offset_corrected_mm)},
             {left + plot_w, y_of(report.mpjpe_offset_corrected_mm)}, kCorrectedColour);

  // Title and legend.
  char title[160];
  std::snprintf(title, sizeof(title), "Per-joint error over %d frames (align %s)", report.frames,
                AlignName(report.align));
  cv::putText(image, title, {left, 28}, cv::FONT_HERSHEY_SIMPLEX, 0.65, kInk, 1, cv::LINE_AA);
  char legend[2][96];
  std::snprintf(legend[0], sizeof(legend[0]), "error, mean %.1f mm", report.mpjpe_mm);
  std::snprintf(legend[1], sizeof(legend[1]), "offset corrected, mean %.1f mm",
                report.mpjpe_offset_corrected_mm);
  const cv::Scalar colours[2] = {kErrorColour, kCorrectedColour};
  int x = left;
  for (int i = 0; i < 2; ++i) {
    cv::rectangle(image, cv::Point(x, 40), cv::Point(x + 14, 54), colours[i], cv::FILLED);
    cv::putText(image, legend[i], {x + 20, 53}, cv::FONT_HERSHEY_SIMPLEX, 0.5, kInk, 1,
                cv::LINE_AA);
    int baseline = 0;
    x += 40 + cv::getTextSize(legend[i], cv::FONT_HERSHEY_SIMPLEX, 0.5, 1, &baseline).width;
  }

  ColorImage picture(image.cols, image.rows);
  for (int y = 0; y < image.rows; ++y) {
    const uint8_t* bgr = image.ptr<uint8_t>(y);
    for (int x = 0; x < image.cols; ++x, bgr += 3) picture(x, y) = Rgb8{bgr[2], bgr[1], bgr[0]};
  }
  return ReplaceColorPng(png_path, picture);
}

}  // namespace mocap
