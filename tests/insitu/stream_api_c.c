/* The C API from C: a deterministic field per step, each step put through
 * brickfmt/stream.h in slabs of a chosen thickness and also written as a raw dump, so
 * insitu_test.sh can compare each step's file with brick-convert of its dump.
 *   stream_api_c DIR NX NY NZ STEPS SLAB copy|borrow "OPTIONS"
 * Writes DIR/c_%04d.brick, DIR/c.series.json and DIR/c_%04d.raw. Exit 0, or 1 with the
 * library's message. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "brickfmt/stream.h"

static int check(int rc, const char* what) {
  if (rc != BRICKFMT_OK) {
    fprintf(stderr, "stream_api_c: %s: status %d: %s\n", what, rc, brickfmt_stream_last_error());
    exit(1);
  }
  return rc;
}

int main(int argc, char** argv) {
  if (argc != 9) {
    fprintf(stderr, "usage: stream_api_c DIR NX NY NZ STEPS SLAB copy|borrow OPTIONS\n");
    return 2;
  }
  const char* dir = argv[1];
  const uint64_t nx = strtoull(argv[2], 0, 10), ny = strtoull(argv[3], 0, 10), nz = strtoull(argv[4], 0, 10);
  const int steps = atoi(argv[5]);
  const uint64_t slab = strtoull(argv[6], 0, 10);
  const unsigned flags = strcmp(argv[7], "borrow") == 0 ? BRICKFMT_STREAM_BORROW : BRICKFMT_STREAM_COPY;

  brickfmt_stream_options* opt = brickfmt_stream_options_new();
  check(brickfmt_stream_options_parse(opt, argv[8]), "options");
  brickfmt_volume vol = {{nx, ny, nz}, BRICKFMT_F32, 1, {0, 0, 0}, {0, 0, 0}};
  char pattern[4096];
  snprintf(pattern, sizeof pattern, "%s/c_%%04d.brick", dir);
  brickfmt_stream* s = NULL;
  check(brickfmt_stream_open(pattern, &vol, opt, &s), "open");
  brickfmt_stream_options_free(opt);

  const uint64_t plane = nx * ny;
  float* buf = malloc(sizeof(float) * plane * slab);
  for (int t = 0; t < steps; ++t) {
    char raw[4096];
    snprintf(raw, sizeof raw, "%s/c_%04d.raw", dir, t * 10);
    FILE* f = fopen(raw, "wb");
    if (!f) return 1;
    check(brickfmt_stream_begin_step(s, t * 10, 0.25 * t), "begin_step");
    for (uint64_t z0 = 0; z0 < nz; z0 += slab) {
      const uint64_t n = z0 + slab <= nz ? slab : nz - z0;
      for (uint64_t z = 0; z < n; ++z)
        for (uint64_t i = 0; i < plane; ++i) {
          const uint64_t x = i % nx, y = i / nx;
          buf[z * plane + i] = (float)(sin(0.1 * x + 0.05 * t) * cos(0.07 * y) + 0.01 * (double)(z0 + z) * t);
        }
      if (fwrite(buf, sizeof(float), plane * n, f) != plane * n) return 1;
      check(brickfmt_stream_put_slab(s, z0, n, buf, sizeof(float) * plane * n, flags), "put_slab");
    }
    if (fclose(f) != 0) return 1;
    check(brickfmt_stream_end_step(s), "end_step");
  }
  brickfmt_stream_stats st;
  check(brickfmt_stream_get_stats(s, &st), "stats");
  check(brickfmt_stream_close(s), "close");
  printf("bytes_in %llu queue_peak %llu\n", (unsigned long long)st.bytes_in, (unsigned long long)st.queue_peak_bytes);
  free(buf);
  return 0;
}
