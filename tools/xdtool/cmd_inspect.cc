// xdtool inspect FILE: validates any xdiffuser blob (planner pack, dataset) in full and
// lists its sections. Exits 1 with the reason on a truncated or damaged file.
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include "commands.h"
#include "xd/rtcore/blob.h"
#include "xd/rtcore/byte_reader.h"

namespace xd::tool {
namespace {

void print_fourcc(uint32_t v) {
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((v >> (8 * i)) & 0xff);
    std::putchar(c >= 32 && c < 127 ? c : '?');
  }
}

}  // namespace

int run_inspect(int argc, char** argv) {
  if (argc != 2 || std::strcmp(argv[1], "--help") == 0) {
    std::printf("usage: xdtool inspect FILE\n\nValidates an xdiffuser file (header, sizes, CRCs of the file\n"
                "and of every section) and lists its sections. Exit code 1 if it is damaged.\n");
    return argc == 2 ? 0 : 2;
  }
  std::ifstream in(argv[1], std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "inspect: cannot open %s\n", argv[1]);
    return 1;
  }
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() < kBlobHeaderBytes) {
    std::fprintf(stderr, "inspect: %s: truncated: %zu bytes, shorter than the %zu-byte header\n", argv[1],
                 bytes.size(), kBlobHeaderBytes);
    return 1;
  }
  // The file names its own type; the type's reader checks magic and version again.
  const uint32_t magic = load_le32(bytes.data());
  const uint16_t version = load_le16(bytes.data() + 4);
  BlobReader reader;
  const Status s = reader.open(ByteSpan(bytes.data(), bytes.size()), magic, version);
  if (s != Status::kOk) {
    std::fprintf(stderr, "inspect: %s: %s (%s", argv[1], reader.error().message, status_name(s));
    if (reader.error().section >= 0) std::fprintf(stderr, ", section %d", reader.error().section);
    std::fprintf(stderr, ")\n");
    return 1;
  }
  std::printf("%s: type ", argv[1]);
  print_fourcc(magic);
  std::printf(" version %u, %zu bytes, %u sections, all CRCs ok\n", version, bytes.size(), reader.section_count());
  for (uint16_t i = 0; i < reader.section_count(); ++i) {
    const BlobSection sec = reader.section(i);
    std::printf("  ");
    print_fourcc(sec.type);
    std::printf("  %10zu bytes at offset %zu\n", sec.bytes.size(),
                static_cast<size_t>(sec.bytes.data() - bytes.data()));
  }
  return 0;
}

}  // namespace xd::tool
