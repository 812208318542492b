#include "xd/sim/map_image.h"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>

namespace xd::sim {
namespace {

Status fail(std::string* error, Status status, const std::string& why) {
  if (error != nullptr) *error = why;
  return status;
}

bool is_space(uint8_t c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }

// A cursor over the PGM header: whitespace and '#' comments (to the end of the line) between
// tokens, unsigned decimal numbers.
struct PgmCursor {
  const uint8_t* data;
  size_t size;
  size_t pos = 0;

  void skip_space_and_comments() {
    while (pos < size) {
      if (data[pos] == '#') {
        while (pos < size && data[pos] != '\n' && data[pos] != '\r') ++pos;
      } else if (is_space(data[pos])) {
        ++pos;
      } else {
        return;
      }
    }
  }
  // False when there is no number here or it exceeds limit.
  bool number(uint64_t limit, uint64_t* out) {
    if (pos >= size || data[pos] < '0' || data[pos] > '9') return false;
    uint64_t v = 0;
    while (pos < size && data[pos] >= '0' && data[pos] <= '9') {
      v = v * 10 + (data[pos] - '0');
      if (v > limit) return false;
      ++pos;
    }
    *out = v;
    return true;
  }
};

uint8_t scale_to_255(uint64_t v, uint64_t maxval) {
  return static_cast<uint8_t>(maxval == 255 ? v : (v * 255 + maxval / 2) / maxval);
}

// ---- PNG through libpng's classic API. libpng reports errors by longjmp to the setjmp in
// png_decode_rows: every frame it may jump over (its own, read_from_memory) holds only trivial
// objects, and the pixel buffer is sized before the jump point can be reached again.
struct PngSource {
  const uint8_t* data;
  size_t size;
  size_t pos;
  char message[160];
};

void read_from_memory(png_structp png, png_bytep out, png_size_t length) {
  PngSource* src = static_cast<PngSource*>(png_get_io_ptr(png));
  if (length > src->size - src->pos) png_error(png, "the file ends early (truncated)");
  std::memcpy(out, src->data + src->pos, length);
  src->pos += length;
}

void on_png_error(png_structp png, png_const_charp message) {
  PngSource* src = static_cast<PngSource*>(png_get_io_ptr(png));
  std::snprintf(src->message, sizeof(src->message), "%s", message);
  png_longjmp(png, 1);
}

void on_png_warning(png_structp, png_const_charp) {}

struct PngHeader {
  png_uint_32 width = 0, height = 0;
  int bit_depth = 0, color_type = 0, channels = 0;
};

// Stage 1 reads the header (sizes, kind); stage 2 reads the rows into `rows` (interleaved,
// channels bytes per pixel). Returns false with src->message set on a libpng error.
bool png_read_all(PngSource* src, PngHeader* header, uint8_t* (*alloc)(void* user, size_t bytes),
                  void* user) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, src, on_png_error, on_png_warning);
  if (png == nullptr) {
    std::snprintf(src->message, sizeof(src->message), "libpng could not start");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  png_bytep* volatile row_pointers = nullptr;  // volatile: assigned after setjmp, read after a longjmp
  if (info == nullptr || setjmp(png_jmpbuf(png)) != 0) {
    png_free(png, row_pointers);
    png_destroy_read_struct(&png, info != nullptr ? &info : nullptr, nullptr);
    return false;
  }
  png_set_read_fn(png, src, read_from_memory);
  png_set_user_limits(png, 2048 * 4, 2048 * 4);  // refuse absurd sizes inside libpng too
  png_read_info(png, info);
  int interlace = 0;
  png_get_IHDR(png, info, &header->width, &header->height, &header->bit_depth, &header->color_type,
               &interlace, nullptr, nullptr);
  header->channels = png_get_channels(png, info);
  const bool supported =
      header->bit_depth == 8 &&
      (header->color_type == PNG_COLOR_TYPE_GRAY || header->color_type == PNG_COLOR_TYPE_GRAY_ALPHA ||
       header->color_type == PNG_COLOR_TYPE_RGB || header->color_type == PNG_COLOR_TYPE_RGB_ALPHA);
  const uint64_t cells = static_cast<uint64_t>(header->width) * header->height;
  if (!supported || cells > static_cast<uint64_t>(kMaxMapCells)) {
    png_destroy_read_struct(&png, &info, nullptr);
    return true;  // the caller explains the refusal from *header
  }
  (void)png_set_interlace_handling(png);
  png_read_update_info(png, info);
  const size_t row_bytes = png_get_rowbytes(png, info);
  if (row_bytes != static_cast<size_t>(header->width) * header->channels) {
    png_error(png, "unexpected row size");
  }
  uint8_t* pixels = alloc(user, row_bytes * header->height);
  png_bytep* rows = static_cast<png_bytep*>(png_malloc(png, sizeof(png_bytep) * header->height));
  row_pointers = rows;
  for (png_uint_32 r = 0; r < header->height; ++r) rows[r] = pixels + r * row_bytes;
  png_read_image(png, rows);
  png_read_end(png, nullptr);
  png_free(png, row_pointers);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

uint8_t* grow_vector(void* user, size_t bytes) {
  std::vector<uint8_t>* v = static_cast<std::vector<uint8_t>*>(user);
  v->assign(bytes, 0);
  return v->data();
}

const char* png_colour_name(int color_type) {
  switch (color_type) {
    case PNG_COLOR_TYPE_GRAY: return "grey";
    case PNG_COLOR_TYPE_GRAY_ALPHA: return "grey + alpha";
    case PNG_COLOR_TYPE_RGB: return "RGB";
    case PNG_COLOR_TYPE_RGB_ALPHA: return "RGBA";
    case PNG_COLOR_TYPE_PALETTE: return "palette";
  }
  return "unknown colour type";
}

}  // namespace

Status decode_pgm(const uint8_t* data, size_t size, GrayImage* out, std::string* error) {
  if (out == nullptr || (data == nullptr && size > 0)) return Status::kInvalidArgument;
  if (size < 2 || data[0] != 'P' || (data[1] != '5' && data[1] != '2')) {
    return fail(error, Status::kBadMagic, "PGM: not a P5 or P2 file");
  }
  const bool binary = data[1] == '5';
  PgmCursor cur{data, size, 2};
  uint64_t width = 0, height = 0, maxval = 0;
  const char* names[3] = {"width", "height", "maxval"};
  uint64_t* fields[3] = {&width, &height, &maxval};
  for (int k = 0; k < 3; ++k) {
    const size_t before = cur.pos;
    cur.skip_space_and_comments();
    if (cur.pos >= size)
      return fail(error, Status::kTruncated, std::string("PGM: the header ends before the ") + names[k]);
    if (cur.pos == before)
      return fail(error, Status::kCorrupt, std::string("PGM: expected whitespace before the ") + names[k]);
    if (!cur.number(65535, fields[k])) {
      return fail(error, Status::kCorrupt,
                  std::string("PGM: the ") + names[k] + " is not a number of at most 65535");
    }
  }
  if (width == 0 || height == 0 || maxval == 0)
    return fail(error, Status::kCorrupt, "PGM: width, height and maxval must be > 0");
  if (maxval > 255) {
    return fail(error, Status::kUnsupported,
                "PGM: maxval " + std::to_string(maxval) + " is a 16-bit image: save the map as 8-bit grey");
  }
  const uint64_t cells = width * height;
  if (cells > static_cast<uint64_t>(kMaxMapCells)) {
    return fail(error, Status::kOutOfRange,
                "PGM: " + std::to_string(width) + " x " + std::to_string(height) +
                    " pixels, over the limit of " + std::to_string(kMaxMapCells) + " cells (2048 x 2048)");
  }
  if (cur.pos >= size || !is_space(data[cur.pos])) {
    return fail(error, cur.pos >= size ? Status::kTruncated : Status::kCorrupt,
                "PGM: expected one whitespace byte after maxval");
  }
  ++cur.pos;
  GrayImage image;
  image.width = static_cast<int>(width);
  image.height = static_cast<int>(height);
  const std::string dims =
      std::to_string(width) + " x " + std::to_string(height) + " = " + std::to_string(cells);
  if (binary) {
    const size_t have = size - cur.pos;
    if (have < cells) {
      return fail(error, Status::kTruncated,
                  "PGM: header says " + dims + " pixel bytes but " + std::to_string(have) + " follow");
    }
    if (have > cells) {
      return fail(error, Status::kCorrupt,
                  "PGM: header says " + dims + " pixel bytes but " + std::to_string(have) +
                      " follow (wrong width or height?)");
    }
    image.pixels.resize(cells);
    for (uint64_t k = 0; k < cells; ++k) {
      const uint8_t v = data[cur.pos + k];
      if (v > maxval)
        return fail(error, Status::kCorrupt, "PGM: pixel " + std::to_string(k) + " is above maxval");
      image.pixels[k] = scale_to_255(v, maxval);
    }
  } else {
    image.pixels.reserve(cells);
    for (uint64_t k = 0; k < cells; ++k) {
      while (cur.pos < size && is_space(data[cur.pos])) ++cur.pos;
      if (cur.pos >= size) {
        return fail(error, Status::kTruncated,
                    "PGM: header says " + dims + " pixels but only " + std::to_string(k) + " numbers follow");
      }
      uint64_t v = 0;
      if (!cur.number(maxval, &v) || (cur.pos < size && !is_space(data[cur.pos]))) {
        return fail(error, Status::kCorrupt,
                    "PGM: pixel " + std::to_string(k) + " is not a number from 0 to maxval " +
                        std::to_string(maxval));
      }
      image.pixels.push_back(scale_to_255(v, maxval));
    }
    while (cur.pos < size && is_space(data[cur.pos])) ++cur.pos;
    if (cur.pos != size) {
      return fail(error, Status::kCorrupt,
                  "PGM: more data after the " + dims + " pixels (wrong width or height?)");
    }
  }
  *out = std::move(image);
  return Status::kOk;
}

Status decode_png(const uint8_t* data, size_t size, GrayImage* out, std::string* error) {
  if (out == nullptr || (data == nullptr && size > 0)) return Status::kInvalidArgument;
  if (size < 8 || png_sig_cmp(data, 0, 8) != 0)
    return fail(error, Status::kBadMagic, "PNG: no PNG signature");
  PngSource src{data, size, 0, {0}};
  PngHeader header;
  std::vector<uint8_t> interleaved;
  if (!png_read_all(&src, &header, grow_vector, &interleaved)) {
    const bool short_file = std::strstr(src.message, "truncated") != nullptr;
    return fail(error, short_file ? Status::kTruncated : Status::kCorrupt,
                std::string("PNG: ") + src.message);
  }
  if (header.bit_depth != 8 || header.color_type == PNG_COLOR_TYPE_PALETTE) {
    return fail(error, Status::kUnsupported,
                "PNG: " + std::to_string(header.bit_depth) + "-bit " + png_colour_name(header.color_type) +
                    " images are not supported: save the map as 8-bit grey");
  }
  const uint64_t cells = static_cast<uint64_t>(header.width) * header.height;
  if (cells > static_cast<uint64_t>(kMaxMapCells)) {
    return fail(error, Status::kOutOfRange,
                "PNG: " + std::to_string(header.width) + " x " + std::to_string(header.height) +
                    " pixels, over the limit of " + std::to_string(kMaxMapCells) + " cells (2048 x 2048)");
  }
  if (interleaved.size() != cells * header.channels || header.channels < 1 || header.channels > 4) {
    return fail(error, Status::kCorrupt, "PNG: unexpected pixel layout");
  }
  // map_server: the mean of the colour channels; an alpha channel is not a colour.
  const int colours = header.channels >= 3 ? 3 : 1;
  GrayImage image;
  image.width = static_cast<int>(header.width);
  image.height = static_cast<int>(header.height);
  image.pixels.resize(cells);
  for (uint64_t k = 0; k < cells; ++k) {
    int sum = 0;
    for (int ch = 0; ch < colours; ++ch) sum += interleaved[k * header.channels + ch];
    image.pixels[k] = static_cast<uint8_t>(sum / colours);
  }
  *out = std::move(image);
  return Status::kOk;
}

Status decode_map_image(const uint8_t* data, size_t size, GrayImage* out, std::string* error) {
  if (size >= 2 && data[0] == 'P' && (data[1] == '5' || data[1] == '2'))
    return decode_pgm(data, size, out, error);
  if (size >= 8 && png_sig_cmp(data, 0, 8) == 0) return decode_png(data, size, out, error);
  return fail(error, Status::kBadMagic, "the image is neither PGM (P5, P2) nor PNG");
}

}  // namespace xd::sim
