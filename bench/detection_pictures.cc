// Pictures of the shipped body-part forest (docs/detection.md): the confusion matrix over held-out
// synthetic images (docs/images/part_confusion.png) and the labels it gives a real Kinect frame,
// ../shared/data/depth/pcl/five_people.pcd (docs/images/five_people_parts.png).
//
//   build/bin/detection_pictures [FOREST=data/detector/parts.forest] [OUT_DIR=docs/images]
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <memory>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "mocap/detection/part_forest.h"
#include "mocap/render/renderer.h"
#include "mocap/synth/part_training_data.h"

namespace {

using namespace mocap;

const char* const kPartNames[kNumParts] = {
    "pelvis",   "abdomen",  "chest",     "head",     "l upper arm", "l forearm",
    "l hand",   "r upper arm", "r forearm", "r hand", "l thigh",     "l shank",
    "l foot",   "r thigh",  "r shank",   "r foot"};

const cv::Vec3b kPartColours[kNumParts] = {
    {75, 25, 230},  {75, 180, 60},  {25, 225, 255}, {200, 130, 0},  {48, 130, 245},
    {180, 30, 145}, {240, 240, 70}, {230, 50, 240}, {60, 245, 210}, {190, 190, 250},
    {128, 128, 0},  {255, 190, 230}, {40, 110, 170}, {200, 250, 255}, {0, 0, 128},
    {195, 255, 170}};  // BGR

// LZF decompression (liblzf's format, as PCD's binary_compressed uses). False on corrupt data.
bool LzfDecompress(const uint8_t* in, size_t in_size, uint8_t* out, size_t out_size) {
  size_t i = 0, o = 0;
  while (i < in_size) {
    const unsigned control = in[i++];
    if (control < 32) {  // literal run of control + 1 bytes
      const size_t length = control + 1;
      if (i + length > in_size || o + length > out_size) return false;
      std::memcpy(out + o, in + i, length);
      i += length;
      o += length;
    } else {  // back reference
      size_t length = control >> 5;
      if (length == 7) {
        if (i >= in_size) return false;
        length += in[i++];
      }
      length += 2;
      if (i >= in_size) return false;
      const size_t offset = ((control & 0x1f) << 8) + in[i++] + 1;
      if (offset > o || o + length > out_size) return false;
      for (size_t k = 0; k < length; ++k, ++o) out[o] = out[o - offset];
    }
  }
  return o == out_size;
}

// The z field (metres) of an organised binary_compressed PCD with fields x y z rgba.
bool ReadPcdDepth(const std::string& path, FloatImage* depth) {
  std::ifstream file(path, std::ios::binary);
  if (!file) return false;
  std::string line;
  int width = 0, height = 0;
  bool compressed = false;
  while (std::getline(file, line)) {
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "WIDTH") words >> width;
    if (key == "HEIGHT") words >> height;
    if (key == "FIELDS" && line != "FIELDS x y z rgba") return false;
    if (key == "DATA") {
      std::string kind;
      words >> kind;
      compressed = kind == "binary_compressed";
      break;
    }
  }
  if (!compressed || width <= 0 || height <= 0) return false;
  uint32_t sizes[2];
  if (!file.read(reinterpret_cast<char*>(sizes), sizeof(sizes))) return false;
  const size_t points = static_cast<size_t>(width) * height;
  if (sizes[1] != points * 16) return false;
  std::vector<uint8_t> in(sizes[0]), out(sizes[1]);
  if (!file.read(reinterpret_cast<char*>(in.data()), sizes[0])) return false;
  if (!LzfDecompress(in.data(), in.size(), out.data(), out.size())) return false;
  depth->Resize(width, height, 0.0f);
  const float* z = reinterpret_cast<const float*>(out.data() + points * 8);  // after x and y
  for (size_t p = 0; p < points; ++p) depth->data()[p] = std::isfinite(z[p]) ? z[p] : 0.0f;
  return true;
}

cv::Mat LabelPicture(const FloatImage& depth, const LabelImage& labels) {
  cv::Mat image(depth.height(), depth.width(), CV_8UC3);
  for (int y = 0; y < depth.height(); ++y) {
    for (int x = 0; x < depth.width(); ++x) {
      const float z = depth(x, y);
      const int grey = z > 0 ? std::clamp(static_cast<int>(255 - 50 * z), 30, 230) : 0;
      cv::Vec3b pixel(grey, grey, grey);
      const uint8_t part = labels(x, y);
      if (part < kNumParts) pixel = kPartColours[part];
      image.at<cv::Vec3b>(y, x) = pixel;
    }
  }
  return image;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string forest_path = argc > 1 ? argv[1] : "data/detector/parts.forest";
  const std::string out_dir = argc > 2 ? argv[2] : "docs/images";
  PartForest forest;
  Status status = forest.Read(forest_path);
  if (!status.ok()) {
    std::fprintf(stderr, "detection_pictures: %s\n", status.message().c_str());
    return 1;
  }
  PartClassifier classifier(&forest);

  // Held-out synthetic images, as mocap-train-detector draws them (indices from 2^40).
  PartTrainingDataOptions data_options;
  data_options.motion_dir = "../shared/data/motion/cmu";
  std::unique_ptr<PartTrainingData> data;
  status = PartTrainingData::Create(data_options, &data);
  if (!status.ok()) {
    std::fprintf(stderr, "detection_pictures: %s\n", status.message().c_str());
    return 1;
  }
  std::vector<int64_t> confusion;
  FloatImage depth;
  LabelImage labels, foreground, predicted;
  constexpr int kImages = 100;
  for (int i = 0; i < kImages; ++i) {
    data->Generate((uint64_t{1} << 40) + i, &depth, &labels);
    foreground.Resize(labels.width(), labels.height());
    for (size_t p = 0; p < labels.size(); ++p) foreground.data()[p] = labels.data()[p] != kNoPart;
    classifier.ClassifyPixels(depth, foreground, 1, &predicted);
    const double accuracy = PartAccuracy(labels, predicted, &confusion);
    if (i == 0) {
      cv::Mat pair;
      cv::hconcat(LabelPicture(depth, labels), LabelPicture(depth, predicted), pair);
      cv::imwrite(out_dir + "/part_labels_heldout.png", pair);
      std::printf("held-out image 0: accuracy %.3f (truth left, forest right)\n", accuracy);
    }
  }
  // Row-normalised confusion matrix: row = true part, column = predicted part.
  constexpr int kCell = 30, kMargin = 110;
  cv::Mat matrix(kMargin + kNumParts * kCell, kMargin + kNumParts * kCell, CV_8UC3,
                 cv::Scalar(255, 255, 255));
  int64_t right = 0, all = 0;
  for (int t = 0; t < kNumParts; ++t) {
    int64_t row = 0;
    for (int p = 0; p < kNumParts; ++p) row += confusion[t * kNumParts + p];
    for (int p = 0; p < kNumParts; ++p) {
      const double share = row > 0 ? static_cast<double>(confusion[t * kNumParts + p]) / row : 0;
      const int shade = static_cast<int>(255 * (1.0 - share));
      cv::rectangle(matrix, cv::Rect(kMargin + p * kCell, kMargin + t * kCell, kCell, kCell),
                    cv::Scalar(255, shade, shade), cv::FILLED);
      if (share >= 0.1) {
        cv::putText(matrix, std::to_string(static_cast<int>(100 * share + 0.5)),
                    cv::Point(kMargin + p * kCell + 4, kMargin + t * kCell + 20),
                    cv::FONT_HERSHEY_SIMPLEX, 0.35, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      }
    }
    right += confusion[t * kNumParts + t];
    all += row;
    cv::putText(matrix, kPartNames[t], cv::Point(4, kMargin + t * kCell + 20),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    // Column labels, written vertically.
    cv::Mat text(kCell, kMargin - 4, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::putText(text, kPartNames[t], cv::Point(2, 20), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    cv::Mat rotated;
    cv::rotate(text, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    rotated.copyTo(matrix(cv::Rect(kMargin + t * kCell, 0, kCell, kMargin - 4)));
  }
  cv::imwrite(out_dir + "/part_confusion.png", matrix);
  std::printf("confusion over %d held-out images: accuracy %.3f (rows: true part, columns: "
              "predicted, %% of the row)\n",
              kImages, all > 0 ? static_cast<double>(right) / all : 0.0);

  // The real Kinect frame: everything nearer than 3.5 m labelled (no person segmentation).
  const std::string pcd = "../shared/data/depth/pcl/five_people.pcd";
  if (!ReadPcdDepth(pcd, &depth)) {
    std::fprintf(stderr, "detection_pictures: %s: not read (missing or not binary_compressed)\n",
                 pcd.c_str());
    return 0;
  }
  foreground.Resize(depth.width(), depth.height());
  for (size_t p = 0; p < depth.size(); ++p) {
    foreground.data()[p] = depth.data()[p] > 0.4f && depth.data()[p] < 3.5f;
  }
  classifier.ClassifyPixels(depth, foreground, 1, &predicted);
  cv::imwrite(out_dir + "/five_people_parts.png", LabelPicture(depth, predicted));
  std::printf("wrote %s/part_confusion.png, part_labels_heldout.png, five_people_parts.png\n",
              out_dir.c_str());
  return 0;
}
