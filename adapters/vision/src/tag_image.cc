// Tag36h11Image: the printed pattern of one tag36h11 code, from apriltag's
// own family table, so that rendered and printed tags match what it decodes.

#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/tag36h11.h>

#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "boptgmm/domain/errors.h"

namespace boptgmm {

std::vector<std::uint8_t> Tag36h11Image(int id) {
  apriltag_family_t* family = tag36h11_create();
  const int codes = static_cast<int>(family->ncodes);
  if (id < 0 || id >= codes) {
    tag36h11_destroy(family);
    throw InvalidArgument("Tag36h11Image: id " + std::to_string(id) + " is outside tag36h11's [0, " +
                          std::to_string(codes) + ")");
  }
  image_u8_t* image = apriltag_to_image(family, id);
  std::vector<std::uint8_t> pixels(static_cast<std::size_t>(image->width) *
                                   static_cast<std::size_t>(image->height));
  for (int row = 0; row < image->height; ++row) {
    for (int col = 0; col < image->width; ++col) {
      pixels[static_cast<std::size_t>(row * image->width + col)] = image->buf[row * image->stride + col];
    }
  }
  // image_u8_destroy lives in apriltag-utils: the image is two malloc'd
  // blocks, its pixels and its header.
  std::free(image->buf);
  std::free(image);
  tag36h11_destroy(family);
  return pixels;
}

}  // namespace boptgmm
