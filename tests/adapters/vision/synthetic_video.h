#pragma once
// Writes synthetic frames as a video file, for the live sensor's benchmark:
// the recording a 30 fps camera would have delivered.

#include <string>
#include <vector>

#include "boptgmm/application/ports/camera.h"

namespace boptgmm::testing {

// Writes `count` frames cycling through `frames` (grey, all of one size) as
// an AVI at `fps` (OpenCV's FFmpeg writer) with the codec `fourcc`: "MJPG"
// (what an MJPEG camera sends: JPEG-compressed, which smooths pixel noise)
// or "Y800" (uncompressed grey: a YUYV camera's frames as they are, noise
// and all). False when the writer cannot be opened.
bool WriteSyntheticVideo(const std::string& path, const std::vector<CameraFrame>& frames, int count, double fps,
                         const std::string& fourcc);

}  // namespace boptgmm::testing
