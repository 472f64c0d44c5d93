// PNG encoding and decoding through libpng's memory callbacks (see image.h).
#include "render/image.h"
#include "core/error.h"
#include "core/io.h"

#include <png.h>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace asmplan {

namespace {
// libpng reports errors through longjmp (png_jmpbuf); the functions that call setjmp hold only trivially
// destructible locals, so no destructor is skipped.
struct ErrorState {
  char message[256];
};
void error_fn(png_structp png, png_const_charp msg) {
  auto* st = static_cast<ErrorState*>(png_get_error_ptr(png));
  std::snprintf(st->message, sizeof st->message, "%s", msg);
  png_longjmp(png, 1);
}
void warning_fn(png_structp, png_const_charp) {}
void write_fn(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  out->append(reinterpret_cast<const char*>(data), n);
}
void flush_fn(png_structp) {}

bool encode_impl(const Image* img, std::string* out, ErrorState* err) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, err, error_fn, warning_fn);
  if (!png) return false;
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_set_write_fn(png, out, write_fn, flush_fn);
  png_set_IHDR(png, info, img->width, img->height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  // Mostly flat colour: the Sub/Up filters and a fast zlib level keep encoding well under the render time.
  png_set_compression_level(png, 3);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB | PNG_FILTER_UP);
  png_write_info(png, info);
  for (int y = 0; y < img->height; ++y)
    png_write_row(png, const_cast<png_bytep>(img->pixels.data() + std::size_t(3) * img->width * y));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

struct ReadState {
  const std::string* bytes;
  std::size_t pos;
};
void read_fn(png_structp png, png_bytep data, png_size_t n) {
  auto* st = static_cast<ReadState*>(png_get_io_ptr(png));
  if (st->pos + n > st->bytes->size()) png_error(png, "truncated PNG data");
  std::memcpy(data, st->bytes->data() + st->pos, n);
  st->pos += n;
}

// Pass 1 (rows == nullptr) reads the header into *w, *h; pass 2 decodes into `rows`.
bool decode_impl(ReadState* src, int* w, int* h, png_bytep* rows, ErrorState* err) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, err, error_fn, warning_fn);
  if (!png) return false;
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_set_read_fn(png, src, read_fn);
  png_read_info(png, info);
  png_set_expand(png);
  png_set_strip_16(png);
  png_set_strip_alpha(png);
  png_set_gray_to_rgb(png);
  png_read_update_info(png, info);
  *w = static_cast<int>(png_get_image_width(png, info));
  *h = static_cast<int>(png_get_image_height(png, info));
  if (rows) {
    png_read_image(png, rows);
    png_read_end(png, nullptr);
  }
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}
}  // namespace

std::string encode_png(const Image& img) {
  if (img.width <= 0 || img.height <= 0) throw std::runtime_error("encode_png: empty image");
  std::string out;
  out.reserve(img.pixels.size() / 8);
  ErrorState err{};
  if (!encode_impl(&img, &out, &err)) throw std::runtime_error(std::string("libpng: ") + err.message);
  return out;
}

Image decode_png(const std::string& bytes, const std::string& what) {
  if (bytes.size() < 8 || png_sig_cmp(reinterpret_cast<png_const_bytep>(bytes.data()), 0, 8) != 0)
    throw InputError(what + ": not a PNG file");
  ErrorState err{};
  int w = 0, h = 0;
  ReadState st{&bytes, 0};
  if (!decode_impl(&st, &w, &h, nullptr, &err)) throw InputError(what + ": " + err.message);
  if (w <= 0 || h <= 0 || std::size_t(w) * h > (std::size_t(1) << 28)) throw InputError(what + ": bad PNG size");
  Image img(w, h);
  std::vector<png_bytep> rows(h);
  for (int y = 0; y < h; ++y) rows[y] = img.at(0, y);
  st.pos = 0;
  if (!decode_impl(&st, &w, &h, rows.data(), &err)) throw InputError(what + ": " + err.message);
  return img;
}

Image read_png(const std::string& path) { return decode_png(read_file(path), path); }

}  // namespace asmplan
