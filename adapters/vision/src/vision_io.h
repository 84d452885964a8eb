#pragma once
// Helpers shared by the vision adapter's I/O files (camera sources,
// calibration, the monitor): listing a folder of images and turning an
// OpenCV image into the port's grey CameraFrame. OpenCV stays in src/.

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "boptgmm/application/ports/camera.h"

namespace boptgmm::vision {

// The camera `config` asks for: a V4L2 device without a size of its own is
// asked for the calibration's (`intrinsics`), so a device whose default
// differs fails when it is opened instead of giving every frame the wrong
// size. Recordings and sizes set in the config are left as they are.
CameraSourceConfig CameraAtCalibratedSize(const CameraSourceConfig& config, const CameraIntrinsics& intrinsics);

// The image files (.png .jpg .jpeg .pgm .bmp, any case) directly in
// `folder`, sorted by file name. @throws SensorUnavailable naming the folder
// when it does not exist or cannot be read.
std::vector<std::filesystem::path> ListImageFiles(const std::string& folder);

// Decodes the image file `file` in grey into *image. Returns "" when it
// did, else why not ("cannot be decoded", or OpenCV's refusal of the file,
// e.g. a size over its pixel limit) for the caller to put after the file's
// name in its own error. OpenCV's log lines about a bad file are silenced
// meanwhile: the caller's error says it once.
std::string ReadGrayImage(const std::filesystem::path& file, cv::Mat* image);

// Writes `image` (8-bit grey, BGR or BGRA) as grey into frame->gray, reusing
// its buffer, and sets width and height. @throws SensorUnavailable for
// another depth or channel count (`what` names the image).
void StoreGray(const cv::Mat& image, const std::string& what, CameraFrame* frame);

}  // namespace boptgmm::vision
