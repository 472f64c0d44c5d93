// Captions set in a real font: FreeType rasterises the glyphs of a TrueType font (DejaVu Sans by default,
// found at its Debian path or through fontconfig) with antialiasing, and they are blended onto an Image.
#pragma once
#include "render/image.h"
#include <array>
#include <memory>
#include <string>

namespace asmplan {

inline const char* kCaptionFont = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";  // fonts-dejavu-core

// The font file to use: `preferred` if present, else fontconfig's match for "DejaVu Sans", then
// "sans-serif". Throws InputError when no font file can be found.
std::string find_caption_font(const std::string& preferred = kCaptionFont);

class Font {
 public:
  // Loads `path` at `pixel_size` pixels per em. Throws InputError naming the file if FreeType cannot.
  Font(const std::string& path, int pixel_size);
  ~Font();
  Font(const Font&) = delete;
  Font& operator=(const Font&) = delete;

  int pixel_size() const { return size_; }
  int line_height() const;   // baseline to baseline, pixels
  int ascender() const;      // pixels above the baseline
  int text_width(const std::string& utf8) const;
  // `utf8` shortened with a trailing ellipsis so that it is at most `max_width` pixels wide.
  std::string fit(const std::string& utf8, int max_width) const;
  // Draws `utf8` with its baseline at y (pixels from the top), starting at x, in `rgb`, clipped to img.
  void draw(Image& img, int x, int baseline, const std::string& utf8, std::array<std::uint8_t, 3> rgb) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int size_;
};

}  // namespace asmplan
