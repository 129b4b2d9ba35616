/* A small simulation that knows nothing of brickfmt: explicit heat diffusion on a float32
 * grid (7-point stencil, a hot ball in a cold box, fixed boundaries), dumping the whole
 * field to DIR/heat_%04d.raw after every STEP of ITERS iterations, with plain stdio.
 *   heat_sim DIR NX NY NZ STEPS ITERS [fwrite|rows|write|pwrite-shuffled|header]
 *     fwrite           one fwrite of the whole field per step (default)
 *     rows             one fwrite per x row (many small writes through the stdio buffer)
 *     write            open/write/close, one write per z slice
 *     pwrite-shuffled  open/pwrite, z slices in a scrambled order (out-of-order writes)
 *     header           a 64-byte text header, then the field (captured with offset=64)
 *     threads          open/pwrite from two threads at once, each writing every other z slice
 *     fork             fwrite half, fork a child that writes a dump of its own (heat_child_K.raw)
 *                      and exits, wait for it, fwrite the rest
 *     exec             (one step) write half of the dump, then exec itself to write the rest
 *                      (zeros) to the inherited descriptor: heat_sim --finish FD BYTES
 * Prints "step K compute_s C write_s W cpu_s T" per step on stdout (wall seconds computing and
 * writing, and this thread's CPU seconds for both); exit 0, or 1 if a write fails. */
#include <fcntl.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static double clock_s(clockid_t id) {
  struct timespec t;
  clock_gettime(id, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}
static double now(void) { return clock_s(CLOCK_MONOTONIC); }
/* This thread's CPU time: what the capture costs the simulation itself, whatever the load. */
static double cpu(void) { return clock_s(CLOCK_THREAD_CPUTIME_ID); }

struct slices {
  int fd;
  const float* u;
  long first, nz;
  size_t plane;
  int ok;
};

static void* write_every_other_slice(void* arg) {
  struct slices* w = arg;
  const size_t bytes = w->plane * sizeof(float);
  for (long z = w->first; z < w->nz && w->ok; z += 2)
    w->ok = pwrite(w->fd, w->u + z * w->plane, bytes, (off_t)(z * bytes)) == (ssize_t)bytes;
  return NULL;
}

int main(int argc, char** argv) {
  if (argc == 4 && strcmp(argv[1], "--finish") == 0) { /* the exec'd half of mode exec */
    const int fd = atoi(argv[2]);
    size_t left = strtoull(argv[3], 0, 10);
    static char zeros[1 << 16];
    while (left > 0) {
      const ssize_t w = write(fd, zeros, left < sizeof zeros ? left : sizeof zeros);
      if (w <= 0) return 1;
      left -= (size_t)w;
    }
    return close(fd) == 0 ? 0 : 1;
  }
  if (argc < 7) {
    fprintf(stderr, "usage: heat_sim DIR NX NY NZ STEPS ITERS [fwrite|rows|write|pwrite-shuffled|header]\n");
    return 2;
  }
  const char* dir = argv[1];
  const long nx = atol(argv[2]), ny = atol(argv[3]), nz = atol(argv[4]);
  const int steps = atoi(argv[5]), iters = atoi(argv[6]);
  const char* mode = argc > 7 ? argv[7] : "fwrite";
  const size_t n = (size_t)nx * ny * nz, plane = (size_t)nx * ny;
  float* u = malloc(n * sizeof(float));
  float* v = malloc(n * sizeof(float));
  if (!u || !v) return 1;
  for (long z = 0; z < nz; ++z)
    for (long y = 0; y < ny; ++y)
      for (long x = 0; x < nx; ++x) {
        const double dx = x - 0.4 * nx, dy = y - 0.5 * ny, dz = z - 0.6 * nz;
        const double r = sqrt(dx * dx + dy * dy + dz * dz);
        u[(z * ny + y) * nx + x] = r < 0.2 * nx ? 100.0f : 0.0f;
      }
  memcpy(v, u, n * sizeof(float));
  const float alpha = 0.1f;
  for (int s = 0; s < steps; ++s) {
    const double t0 = now(), c0 = cpu();
    for (int it = 0; it < iters; ++it) {
      for (long z = 1; z < nz - 1; ++z)
        for (long y = 1; y < ny - 1; ++y) {
          const size_t row = (z * ny + y) * nx;
          for (long x = 1; x < nx - 1; ++x) {
            const size_t i = row + x;
            v[i] = u[i] +
                   alpha * (u[i - 1] + u[i + 1] + u[i - nx] + u[i + nx] + u[i - plane] + u[i + plane] - 6.0f * u[i]);
          }
        }
      float* w = u;
      u = v;
      v = w;
    }
    const double t1 = now();
    char path[4096];
    snprintf(path, sizeof path, "%s/heat_%04d.raw", dir, s);
    int ok = 1;
    if (strcmp(mode, "threads") == 0) {
      const int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd < 0) return 1;
      struct slices a = {fd, u, 0, nz, plane, 1}, b = {fd, u, 1, nz, plane, 1};
      pthread_t t;
      pthread_create(&t, NULL, write_every_other_slice, &b);
      write_every_other_slice(&a);
      pthread_join(t, NULL);
      ok = close(fd) == 0 && a.ok && b.ok;
    } else if (strcmp(mode, "exec") == 0) {
      const int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const size_t half = n / 2 * sizeof(float);
      if (fd < 0 || write(fd, u, half) != (ssize_t)half) return 1;
      char fd_text[16], rest[32];
      snprintf(fd_text, sizeof fd_text, "%d", fd);
      snprintf(rest, sizeof rest, "%zu", n * sizeof(float) - half);
      execl(argv[0], argv[0], "--finish", fd_text, rest, (char*)0);
      return 1;
    } else if (strcmp(mode, "fork") == 0) {
      FILE* f = fopen(path, "wb");
      if (!f) return 1;
      ok = fwrite(u, sizeof(float), n / 2, f) == n / 2 && fflush(f) == 0;
      const pid_t child = fork();
      if (child == 0) {
        char other[4096];
        snprintf(other, sizeof other, "%s/heat_child_%d.raw", dir, s);
        FILE* g = fopen(other, "wb");
        const int good = g && fwrite(u, sizeof(float), n, g) == n && fclose(g) == 0;
        exit(good ? 0 : 1);
      }
      int status = 0;
      ok = ok && child > 0 && waitpid(child, &status, 0) == child && WIFEXITED(status) && WEXITSTATUS(status) == 0;
      ok = ok && fwrite(u + n / 2, sizeof(float), n - n / 2, f) == n - n / 2;
      ok = fclose(f) == 0 && ok;
    } else if (strcmp(mode, "write") == 0 || strcmp(mode, "pwrite-shuffled") == 0) {
      const int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd < 0) return 1;
      for (long k = 0; k < nz && ok; ++k) {
        /* 7 is coprime with most depths: a permutation that jumps about */
        const long z = strcmp(mode, "write") == 0 || nz % 7 == 0 ? k : (k * 7) % nz;
        const char* p = (const char*)(u + z * plane);
        const size_t bytes = plane * sizeof(float);
        const ssize_t w = strcmp(mode, "write") == 0 ? write(fd, p, bytes) : pwrite(fd, p, bytes, z * bytes);
        ok = w == (ssize_t)bytes;
      }
      ok = close(fd) == 0 && ok;
    } else {
      FILE* f = fopen(path, "wb");
      if (!f) return 1;
      if (strcmp(mode, "header") == 0) {
        char header[64];
        memset(header, ' ', sizeof header);
        snprintf(header, sizeof header, "heat_sim step %d %ldx%ldx%ld float32", s, nx, ny, nz);
        header[63] = '\n';
        ok = fwrite(header, 1, sizeof header, f) == sizeof header;
      }
      if (strcmp(mode, "rows") == 0) {
        for (size_t r = 0; r < n / nx && ok; ++r) ok = fwrite(u + r * nx, sizeof(float), nx, f) == (size_t)nx;
      } else {
        ok = ok && fwrite(u, sizeof(float), n, f) == n;
      }
      ok = fclose(f) == 0 && ok;
    }
    const double t2 = now(), c2 = cpu();
    if (!ok) {
      fprintf(stderr, "heat_sim: writing %s failed\n", path);
      return 1;
    }
    printf("step %d compute_s %.6f write_s %.6f cpu_s %.6f\n", s, t1 - t0, t2 - t1, c2 - c0);
    fflush(stdout);
  }
  free(u);
  free(v);
  return 0;
}
