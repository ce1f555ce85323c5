// Test helper of tests/mocap_track_video_test.cmake: reads an overlay video back with OpenCV's
// videoio and checks its size, its frame count and that every camera's half shows the fit (a
// share of the body's pixels tinted green, region 1 of the failure detector).
//   overlay_video_check FILE.mp4 WIDTH HEIGHT FRAMES CAMERAS [FRAME.png]
// Exit 0 when all hold, 1 otherwise.
#include <cstdio>
#include <iostream>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

int main(int argc, char** argv) {
  if (argc < 6) {
    std::cerr << "usage: overlay_video_check FILE.mp4 WIDTH HEIGHT FRAMES CAMERAS [FRAME.png]\n";
    return 2;
  }
  const int width = std::stoi(argv[2]), height = std::stoi(argv[3]), frames = std::stoi(argv[4]),
            cameras = std::stoi(argv[5]);
  cv::VideoCapture video(argv[1], cv::CAP_FFMPEG);
  if (!video.isOpened()) {
    std::cerr << "FAIL " << argv[1] << ": OpenCV cannot open it\n";
    return 1;
  }
  int failures = 0, count = 0;
  double worst_share = 1.0;
  cv::Mat frame;
  while (video.read(frame)) {
    if (frame.cols != width || frame.rows != height) {
      std::cerr << "FAIL frame " << count << " is " << frame.cols << "x" << frame.rows << "\n";
      ++failures;
      break;
    }
    if (count == frames / 2 && argc > 6) cv::imwrite(argv[6], frame);
    for (int c = 0; c < cameras; ++c) {
      // Green-tinted pixels (region 1: observed and rendered agree) in this camera's part.
      const int x0 = c * width / cameras, x1 = (c + 1) * width / cameras;
      int green = 0;
      for (int y = 0; y < frame.rows; ++y) {
        const cv::Vec3b* row = frame.ptr<cv::Vec3b>(y);
        for (int x = x0; x < x1; ++x)
          green += row[x][1] > row[x][2] + 40 && row[x][1] > row[x][0] + 40;
      }
      const double share = static_cast<double>(green) / ((x1 - x0) * frame.rows);
      worst_share = std::min(worst_share, share);
    }
    ++count;
  }
  if (count != frames) {
    std::cerr << "FAIL " << count << " frames, expected " << frames << "\n";
    ++failures;
  }
  if (!(worst_share > 0.01)) {
    std::cerr << "FAIL a camera's picture shows no fit (green share " << worst_share << ")\n";
    ++failures;
  }
  std::cout << argv[1] << ": " << count << " frames of " << width << "x" << height << ", "
            << cameras << " cameras side by side, least green share " << worst_share << "\n";
  return failures == 0 ? 0 : 1;
}
