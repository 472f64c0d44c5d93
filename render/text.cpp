// Caption text through FreeType and fontconfig (see text.h).
#include "render/text.h"
#include "core/error.h"

#include <fontconfig/fontconfig.h>
#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <filesystem>
#include <vector>

namespace asmplan {

namespace {

// A fresh configuration per lookup (it honours FONTCONFIG_FILE at the time of the call); only used when
// the Debian font file is missing.
std::string fontconfig_match(const char* pattern) {
  std::string out;
  FcConfig* cfg = FcInitLoadConfigAndFonts();
  if (!cfg) return out;
  FcPattern* pat = FcNameParse(reinterpret_cast<const FcChar8*>(pattern));
  if (pat) {
    FcConfigSubstitute(cfg, pat, FcMatchPattern);
    FcDefaultSubstitute(pat);
    FcResult result = FcResultNoMatch;
    FcPattern* match = FcFontMatch(cfg, pat, &result);
    if (match) {
      FcChar8* file = nullptr;
      if (FcPatternGetString(match, FC_FILE, 0, &file) == FcResultMatch && file) out = reinterpret_cast<char*>(file);
      FcPatternDestroy(match);
    }
    FcPatternDestroy(pat);
  }
  FcConfigDestroy(cfg);
  return out;
}

// Decodes UTF-8 into code points; invalid bytes become U+FFFD.
std::vector<char32_t> decode_utf8(const std::string& s) {
  std::vector<char32_t> out;
  for (std::size_t i = 0; i < s.size();) {
    unsigned char c = static_cast<unsigned char>(s[i]);
    int n = c < 0x80 ? 0 : (c >> 5) == 6 ? 1 : (c >> 4) == 14 ? 2 : (c >> 3) == 30 ? 3 : -1;
    if (n < 0 || i + n >= s.size()) {  // a stray continuation byte, or a sequence cut at the end
      out.push_back(0xFFFD);
      ++i;
      continue;
    }
    char32_t cp = n == 0 ? c : (c & (0x3F >> n));
    bool ok = true;
    for (int k = 1; k <= n; ++k) {
      unsigned char d = static_cast<unsigned char>(s[i + k]);
      if ((d >> 6) != 2) ok = false;
      cp = (cp << 6) | (d & 0x3F);
    }
    if (!ok) {
      out.push_back(0xFFFD);
      ++i;
      continue;
    }
    out.push_back(cp);
    i += n + 1;
  }
  return out;
}

// Byte length of the first `count` code points of s.
std::size_t utf8_prefix(const std::string& s, std::size_t count) {
  std::size_t i = 0;
  for (std::size_t k = 0; k < count && i < s.size(); ++k) {
    ++i;
    while (i < s.size() && (static_cast<unsigned char>(s[i]) >> 6) == 2) ++i;
  }
  return i;
}
}  // namespace

std::string find_caption_font(const std::string& preferred) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(preferred, ec)) return preferred;
  for (const char* pattern : {"DejaVu Sans", "sans-serif"}) {
    std::string f = fontconfig_match(pattern);
    if (!f.empty() && std::filesystem::is_regular_file(f, ec)) return f;
  }
  throw InputError("no font for the captions: " + preferred +
                   " is missing and fontconfig matches no sans-serif font (install fonts-dejavu-core, "
                   "or render with --no-captions)");
}

struct Font::Impl {
  FT_Library lib = nullptr;
  FT_Face face = nullptr;
};

Font::Font(const std::string& path, int pixel_size) : impl_(std::make_unique<Impl>()), size_(pixel_size) {
  if (FT_Init_FreeType(&impl_->lib) != 0) throw InputError("cannot initialise FreeType");
  if (FT_New_Face(impl_->lib, path.c_str(), 0, &impl_->face) != 0) {
    FT_Done_FreeType(impl_->lib);
    impl_->lib = nullptr;
    throw InputError(path + ": FreeType cannot load this font file");
  }
  if (FT_Set_Pixel_Sizes(impl_->face, 0, static_cast<FT_UInt>(pixel_size)) != 0) {
    FT_Done_Face(impl_->face);
    FT_Done_FreeType(impl_->lib);
    impl_->lib = nullptr;
    throw InputError(path + ": cannot set the font size " + std::to_string(pixel_size));
  }
}

Font::~Font() {
  if (impl_->face) FT_Done_Face(impl_->face);
  if (impl_->lib) FT_Done_FreeType(impl_->lib);
}

int Font::line_height() const { return static_cast<int>((impl_->face->size->metrics.height + 63) >> 6); }
int Font::ascender() const { return static_cast<int>((impl_->face->size->metrics.ascender + 63) >> 6); }

namespace {

// Walks the glyphs of `utf8` from `pen` (26.6 fixed point), kerned: each glyph is loaded with `load_flags`
// and, when it loaded, on(glyph slot, pen at its origin) is called and the pen advanced. Returns the pen.
template <class On>
long walk_glyphs(FT_Face face, const std::string& utf8, long pen, FT_Int32 load_flags, On on) {
  FT_UInt prev = 0;
  bool kerning = FT_HAS_KERNING(face);
  for (char32_t cp : decode_utf8(utf8)) {
    FT_UInt gi = FT_Get_Char_Index(face, cp);
    if (kerning && prev && gi) {
      FT_Vector k;
      FT_Get_Kerning(face, prev, gi, FT_KERNING_DEFAULT, &k);
      pen += k.x;
    }
    prev = gi;
    if (FT_Load_Glyph(face, gi, load_flags) != 0) continue;
    on(face->glyph, pen);
    pen += face->glyph->advance.x;
  }
  return pen;
}

}  // namespace

int Font::text_width(const std::string& utf8) const {
  long pen = walk_glyphs(impl_->face, utf8, 0, FT_LOAD_DEFAULT, [](FT_GlyphSlot, long) {});
  return static_cast<int>((pen + 63) >> 6);
}

std::string Font::fit(const std::string& utf8, int max_width) const {
  if (text_width(utf8) <= max_width) return utf8;
  const std::string ell = "\xE2\x80\xA6";  // U+2026
  std::size_t n = decode_utf8(utf8).size();
  std::size_t lo = 0, hi = n;  // the longest prefix that fits, by bisection
  while (lo < hi) {
    std::size_t mid = (lo + hi + 1) / 2;
    if (text_width(utf8.substr(0, utf8_prefix(utf8, mid)) + ell) <= max_width)
      lo = mid;
    else
      hi = mid - 1;
  }
  return utf8.substr(0, utf8_prefix(utf8, lo)) + ell;
}

void Font::draw(Image& img, int x, int baseline, const std::string& utf8, std::array<std::uint8_t, 3> rgb) const {
  walk_glyphs(impl_->face, utf8, static_cast<long>(x) << 6, FT_LOAD_RENDER, [&](const FT_GlyphSlot g, long pen) {
    const FT_Bitmap& bm = g->bitmap;
    int gx = static_cast<int>((pen + 32) >> 6) + g->bitmap_left;
    int gy = baseline - g->bitmap_top;
    if (bm.pixel_mode == FT_PIXEL_MODE_GRAY)
      for (unsigned r = 0; r < bm.rows; ++r) {
        int y = gy + static_cast<int>(r);
        if (y < 0 || y >= img.height) continue;
        for (unsigned c = 0; c < bm.width; ++c) {
          int px = gx + static_cast<int>(c);
          if (px < 0 || px >= img.width) continue;
          unsigned a = bm.buffer[r * bm.pitch + c];
          if (!a) continue;
          std::uint8_t* p = img.at(px, y);
          for (int k = 0; k < 3; ++k) p[k] = static_cast<std::uint8_t>((p[k] * (255 - a) + rgb[k] * a + 127) / 255);
        }
      }
  });
}

}  // namespace asmplan
