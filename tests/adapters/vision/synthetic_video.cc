#include "synthetic_video.h"

#include <cstdint>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

namespace boptgmm::testing {

bool WriteSyntheticVideo(const std::string& path, const std::vector<CameraFrame>& frames, int count, double fps,
                         const std::string& fourcc) {
  if (frames.empty() || fourcc.size() != 4) return false;
  const CameraFrame& first = frames.front();
  cv::VideoWriter writer(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]), fps,
                         cv::Size(first.width, first.height), /*isColor=*/false);
  if (!writer.isOpened()) return false;
  for (int i = 0; i < count; ++i) {
    const CameraFrame& frame = frames[static_cast<std::size_t>(i) % frames.size()];
    // The writer only reads the pixels.
    const cv::Mat gray(frame.height, frame.width, CV_8UC1, const_cast<std::uint8_t*>(frame.gray.data()));
    writer.write(gray);
  }
  return true;
}

}  // namespace boptgmm::testing
