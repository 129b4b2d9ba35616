// BRICKFMT_API marks what libbrickfmt.so exports: the public API declared in these
// headers. The library is compiled with hidden visibility (-fvisibility=hidden
// -fvisibility-inlines-hidden), so everything else — brickfmt::detail, and the
// instantiations of standard and third-party templates it uses — stays inside it and
// cannot clash with a host program's own copies. Classes with virtual functions that
// callers implement or receive (SlabSource, RandomAccessFile, BrickSource) carry it too,
// so their type information is one across the library boundary.
#pragma once

#if defined(__GNUC__) || defined(__clang__)
#define BRICKFMT_API __attribute__((visibility("default")))
#else
#define BRICKFMT_API
#endif
