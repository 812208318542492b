// Decoders for the images of occupancy-grid maps, into 8-bit grey (occupancy_map.h: GrayImage,
// row 0 at the top). Each checks the declared size against kMaxMapCells before allocating and
// against the data it has. Failures, each with *error saying what: kBadMagic (not that format),
// kTruncated (the data ends early, e.g. "PGM: header says 96 x 72 = 6912 pixel bytes but 6000
// follow"), kCorrupt (malformed, or more data than declared), kOutOfRange (over kMaxMapCells),
// kUnsupported (a valid file of a kind not handled).
//
//   PGM: P5 (binary) and P2 (ASCII), '#' comments in the header, maxval 1..255 (scaled to
//        0..255: v * 255 / maxval, rounded); 16-bit PGM (maxval > 255) is kUnsupported. P5 must
//        have exactly width x height pixel bytes after the header, P2 exactly that many numbers.
//   PNG: through libpng. 8-bit grey, grey + alpha, RGB and RGBA (colour channels averaged as
//        map_server does; alpha ignored); 1/2/4/16-bit and palette images are kUnsupported
//        (convert them to 8-bit grey). Interlaced images are read too.
// decode_map_image picks the decoder from the first bytes ("P5"/"P2", the PNG signature).
// Host only (allocates). Never throws.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include <string>

#include "xd/rtcore/status.h"
#include "xd/sim/occupancy_map.h"

namespace xd::sim {

Status decode_pgm(const uint8_t* data, size_t size, GrayImage* out, std::string* error);
Status decode_png(const uint8_t* data, size_t size, GrayImage* out, std::string* error);
Status decode_map_image(const uint8_t* data, size_t size, GrayImage* out, std::string* error);

}  // namespace xd::sim
