// RGB images in memory and their PNG encoding (libpng). Encoding is deterministic: no time or text chunks,
// fixed compression settings, so the same pixels give the same bytes.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace asmplan {

// 8-bit RGB, rows top to bottom, `pixels[3 * (y * width + x) + c]`.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;

  Image() = default;
  Image(int w, int h, std::uint8_t fill = 255) : width(w), height(h), pixels(std::size_t(3) * w * h, fill) {}
  std::uint8_t* at(int x, int y) { return &pixels[3 * (std::size_t(y) * width + x)]; }
  const std::uint8_t* at(int x, int y) const { return &pixels[3 * (std::size_t(y) * width + x)]; }
};

// PNG bytes of `img` (RGB, 8 bits per channel). Throws std::runtime_error if libpng fails.
std::string encode_png(const Image& img);
// Decodes a PNG (any colour type libpng can expand to 8-bit RGB). Throws InputError naming `what`.
Image decode_png(const std::string& bytes, const std::string& what);
Image read_png(const std::string& path);

}  // namespace asmplan
