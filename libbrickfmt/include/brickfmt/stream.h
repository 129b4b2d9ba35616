/* brickfmt/stream.h — in-situ output: a running program hands its volume to brickfmt
 * slab by slab as it computes it, and gets one .brick file per time step (plus a series
 * manifest, spec/SERIES.md) with no second pass over the data. A plain C ABI, usable
 * from C, C++ and, through the module brickfmt_stream.f90 beside this header, Fortran.
 *
 *   brickfmt_stream_options* opt = brickfmt_stream_options_new();
 *   brickfmt_stream_options_parse(opt, "codec=zstd:1;brick=64;memory=512MiB;threads=1");
 *   brickfmt_volume vol = {{256, 256, 256}, BRICKFMT_F32, 1, {1, 1, 1}, {0, 0, 0}};
 *   brickfmt_stream* s;
 *   if (brickfmt_stream_open("out_%04d.brick", &vol, opt, &s) != BRICKFMT_OK)
 *     fprintf(stderr, "%s\n", brickfmt_stream_last_error());
 *   brickfmt_stream_options_free(opt);
 *   for (int step = 0; step < steps; ++step) {
 *     brickfmt_stream_begin_step(s, step, t);                       // optional: numbers steps 0, 1, ...
 *     for (z = 0; z < 256; z += nz) brickfmt_stream_put_slab(s, z, nz, slab, bytes, BRICKFMT_STREAM_COPY);
 *     brickfmt_stream_end_step(s);                                  // returns at once; built behind
 *   }
 *   brickfmt_stream_close(s);                                       // waits for the last step
 *
 * Each step's file is byte for byte the file `brick-convert` makes of the same voxels
 * written as a raw dump, with the same options (same metadata too: see spec/SERIES.md),
 * because the same one-pass builder makes it: the stream runs build_file on its own
 * worker thread, fed through a bounded hand-off queue. Output is atomic: a step that
 * fails leaves no file under its name.
 *
 * Errors: every function returns a brickfmt_status (0 = BRICKFMT_OK); the message of the
 * last failure on the calling thread is brickfmt_stream_last_error(). Nothing throws or
 * aborts across this ABI. Steps are built asynchronously, so a step's build error
 * surfaces at the next call about that step once the worker has met it (each put of that
 * step, its end_step), and otherwise at wait, poll or close, which report each failed
 * step's error once.
 *
 * Threads: calls on one stream are serialised by the stream (puts from several threads
 * are safe, but the byte order is then theirs to keep). Different streams are independent.
 */
#ifndef BRICKFMT_STREAM_H
#define BRICKFMT_STREAM_H

#include <stdint.h>

#if defined(_WIN32)
#define BRICKFMT_STREAM_API
#else
#define BRICKFMT_STREAM_API __attribute__((visibility("default")))
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* Bumped when a function's meaning changes; additions keep it. */
#define BRICKFMT_STREAM_ABI_VERSION 1

/* Pinned values: the library's ErrorCode. */
typedef enum brickfmt_status {
  BRICKFMT_OK = 0,
  BRICKFMT_INVALID_ARGUMENT = 1, /* a parameter or option out of range, a call out of order */
  BRICKFMT_IO_ERROR = 2,         /* the OS refused a write, create, rename (disk full, permissions) */
  BRICKFMT_CORRUPT = 3,          /* a step ended before all of its voxels were put */
  BRICKFMT_UNSUPPORTED = 4,      /* valid, but not handled by this version (see put_block) */
  BRICKFMT_OUT_OF_MEMORY = 5,    /* the memory budget cannot hold the builder's buffers */
  BRICKFMT_CANCELLED = 6,        /* the step was abandoned, or the stream closed with a step open */
  BRICKFMT_INTERNAL = 7          /* a bug */
} brickfmt_status;

/* Pinned values: the format's voxel type IDs (spec/FORMAT.md). */
typedef enum brickfmt_voxel_type {
  BRICKFMT_U8 = 0,
  BRICKFMT_I8 = 1,
  BRICKFMT_U16 = 2,
  BRICKFMT_I16 = 3,
  BRICKFMT_U32 = 4,
  BRICKFMT_I32 = 5,
  BRICKFMT_U64 = 6,
  BRICKFMT_I64 = 7,
  BRICKFMT_F32 = 8,
  BRICKFMT_F64 = 9
} brickfmt_voxel_type;

/* What every step holds. Voxels are x fastest, then y, then z; components interleaved;
 * native little-endian scalars. 80 bytes, no padding (the Fortran module mirrors it). */
typedef struct brickfmt_volume {
  uint64_t dims[3];    /* x, y, z voxels, each >= 1 */
  int32_t type;        /* a brickfmt_voxel_type */
  uint32_t components; /* 1..4 */
  double spacing[3];   /* distance between voxel centres, > 0; all three 0 means 1,1,1 */
  double origin[3];    /* centre of voxel (0,0,0) */
} brickfmt_volume;

/* put_* flags. COPY: the bytes are copied into the stream's queue and the call returns as
 * soon as they are (it blocks only while the queue is full: back-pressure). BORROW: zero
 * copy — the builder reads the caller's buffer itself, and the call returns only when it
 * has (so the buffer may be reused at once after the call, but the caller waits for the
 * builder to reach these bytes). */
#define BRICKFMT_STREAM_COPY 0u
#define BRICKFMT_STREAM_BORROW 1u

typedef struct brickfmt_stream_options brickfmt_stream_options;
typedef struct brickfmt_stream brickfmt_stream;

/* Options: brick-convert's own names, values and defaults (README "brick-convert"), parsed
 * by the library's functions, so a stream builds exactly what the command line would:
 *   brick, ghost, codec, shuffle, quantize, layout, seed, filter, sub-brick-stats,
 *   memory (a size: 512MiB), threads (default: all cores), fsync (0|1)
 * and the stream's own:
 *   queue     bytes of voxels waiting for the builder before puts block (default
 *             min(256MiB, two steps), at least 2 MiB); a size such as 64MiB
 *   manifest  the series manifest's path (default: derived from the pattern, spec/SERIES.md),
 *             or "none" for no manifest
 *   writer    the program named as the manifest's writer (default "brickfmt-stream VERSION")
 * Values are checked here (BRICKFMT_INVALID_ARGUMENT names the key) and against the volume
 * at open. NULL from _new only when memory is exhausted. */
BRICKFMT_STREAM_API brickfmt_stream_options* brickfmt_stream_options_new(void);
BRICKFMT_STREAM_API int brickfmt_stream_options_set(brickfmt_stream_options* options, const char* key,
                                                    const char* value);
/* "key=value;key=value": pairs separated by ';' (values may hold ',', ':' and '='). */
BRICKFMT_STREAM_API int brickfmt_stream_options_parse(brickfmt_stream_options* options, const char* list);
BRICKFMT_STREAM_API void brickfmt_stream_options_free(brickfmt_stream_options* options);

/* Opens a stream. `pattern` names each step's file: one printf-style integer conversion
 * (%d, %i, %u, with optional 0 flag and width, e.g. %04d) replaced by the step index, and
 * %% for a literal %; a pattern without one allows a single step. `options` may be NULL
 * (all defaults) and may be freed after the call. Checks everything it can before any
 * step: the volume, the options for this volume, the memory budget against the builder's
 * buffers, and that the output and manifest directories are writable.
 * Errors: BRICKFMT_INVALID_ARGUMENT, BRICKFMT_OUT_OF_MEMORY, BRICKFMT_IO_ERROR. */
BRICKFMT_STREAM_API int brickfmt_stream_open(const char* pattern, const brickfmt_volume* volume,
                                             const brickfmt_stream_options* options, brickfmt_stream** out);

/* The checks of brickfmt_stream_open, without opening anything (no thread, no manifest):
 * for a program that wants to know its configuration is good before it starts computing.
 * Errors: as brickfmt_stream_open. */
BRICKFMT_STREAM_API int brickfmt_stream_check(const char* pattern, const brickfmt_volume* volume,
                                              const brickfmt_stream_options* options);

/* A metadata entry for the steps begun after this call (e.g. units). Each entry added makes
 * the files differ from a plain brick-convert of the same voxels (they carry the entry).
 * Errors: BRICKFMT_INVALID_ARGUMENT (empty key; longer than the format allows). */
BRICKFMT_STREAM_API int brickfmt_stream_set_metadata(brickfmt_stream* stream, const char* key, const char* value);

/* Starts a step: its index (greater than the last step's) and the simulation time it holds,
 * recorded in the manifest. Optional: a put with no step open starts step last + 1 (0 first)
 * with time = its index. _begin_step_path names the file itself instead of the pattern
 * (NULL: the pattern). Errors: BRICKFMT_INVALID_ARGUMENT (a step is open; index not
 * increasing; a second step with a pattern that has no conversion). */
BRICKFMT_STREAM_API int brickfmt_stream_begin_step(brickfmt_stream* stream, int64_t step, double time);
BRICKFMT_STREAM_API int brickfmt_stream_begin_step_path(brickfmt_stream* stream, int64_t step, double time,
                                                        const char* path);

/* Puts z-slices [z0, z0 + nz) of the whole x-y plane: nbytes must be dims.x * dims.y * nz *
 * voxel bytes, and z0 the next slice not yet put (slabs come in z order, any thickness).
 * The put that brings the step's last voxel ends the step (end_step is then a no-op).
 * Memory: a COPY put copies into the queue and blocks only while queue= bytes already wait
 * (the producer never holds more than that, plus the builder's own budget, memory=); a
 * BORROW put copies nothing and returns once the builder has read the buffer.
 * Errors: BRICKFMT_INVALID_ARGUMENT (order, size, no room left in the step), or the step's
 * build error if it has already failed (then nothing more of this step is accepted). */
BRICKFMT_STREAM_API int brickfmt_stream_put_slab(brickfmt_stream* stream, uint64_t z0, uint64_t nz, const void* data,
                                                 uint64_t nbytes, unsigned flags);

/* Puts the step's next nbytes bytes, any length (not a whole slice): the voxels in file
 * order continue where the last put ended. This is what the capture interposer uses.
 * Errors: as put_slab. */
BRICKFMT_STREAM_API int brickfmt_stream_put_bytes(brickfmt_stream* stream, const void* data, uint64_t nbytes,
                                                  unsigned flags);

/* Puts the step's next nbytes bytes as bytes [offset, offset + nbytes) of the file open as
 * fd (readable, seekable), without copying them: the worker reads them (pread) when the
 * builder needs them, through a duplicate of fd it closes once the step is built — so fd
 * may be closed after the step's last put, but those bytes of the file must not change
 * before the step is written. For a program that has just written its volume to a file
 * (the capture interposer's tee): the bytes come back from the page cache, and the writing
 * thread copies nothing. Bytes not yet read count against queue= like copied ones.
 * Errors: as put_bytes; BRICKFMT_IO_ERROR when the bytes cannot be read (reported by the
 * step, as a build error). */
BRICKFMT_STREAM_API int brickfmt_stream_put_file(brickfmt_stream* stream, int fd, uint64_t offset, uint64_t nbytes);

/* Puts a block: voxels [origin, origin + extent) per axis, x fastest, dense. Today a block
 * must span the whole x-y plane (origin x = y = 0, extent x, y = dims x, y) and start at the
 * next slice — it is then a slab. Any other block (a rank's box of a domain decomposition)
 * is reserved for the MPI conversion (docs: issue "Beyond one machine") and answered with
 * BRICKFMT_UNSUPPORTED, the step staying open and untouched.
 * Errors: BRICKFMT_UNSUPPORTED, and those of put_slab. */
BRICKFMT_STREAM_API int brickfmt_stream_put_block(brickfmt_stream* stream, const uint64_t origin[3],
                                                  const uint64_t extent[3], const void* data, uint64_t nbytes,
                                                  unsigned flags);

/* Ends the step: returns without waiting for its file (built behind, while the caller goes on).
 * A step ended before all its voxels were put fails: BRICKFMT_CORRUPT, no file. A step whose
 * last voxel was put has ended already: OK, or its error if the worker has met one. No
 * step open: OK. The next put or begin_step starts the next step. */
BRICKFMT_STREAM_API int brickfmt_stream_end_step(brickfmt_stream* stream);

/* Gives up the open step: nothing of it is written (BRICKFMT_OK; no step open: also OK). */
BRICKFMT_STREAM_API int brickfmt_stream_abandon_step(brickfmt_stream* stream);

/* Blocks until every ended step is written (or failed), and returns the first error of a
 * step that no call has returned yet (with a count of any more in the message). */
BRICKFMT_STREAM_API int brickfmt_stream_wait(brickfmt_stream* stream);

/* wait's report without waiting: the first error of a step finished so far that no call has
 * returned yet (BRICKFMT_OK if none). */
BRICKFMT_STREAM_API int brickfmt_stream_poll(brickfmt_stream* stream);

/* wait, then releases the stream (always, whatever it returns). A step still open is
 * abandoned: BRICKFMT_CANCELLED. NULL is accepted (BRICKFMT_OK). */
BRICKFMT_STREAM_API int brickfmt_stream_close(brickfmt_stream* stream);

typedef struct brickfmt_stream_stats {
  uint64_t steps_written;       /* files committed */
  uint64_t steps_failed;        /* steps that left no file (abandoned ones included) */
  uint64_t bytes_in;            /* voxel bytes accepted by put_* */
  uint64_t bytes_out;           /* bytes of the committed files */
  uint64_t queue_bytes;         /* voxel bytes waiting for the builder now */
  uint64_t queue_peak_bytes;    /* the most that ever waited */
  double producer_wait_seconds; /* time put_* spent blocked (full queue, or BORROW) */
  double build_seconds;         /* worker time inside the builder */
} brickfmt_stream_stats;
BRICKFMT_STREAM_API int brickfmt_stream_get_stats(brickfmt_stream* stream, brickfmt_stream_stats* out);

/* The message of the last call on this thread that did not return BRICKFMT_OK ("" if none).
 * Valid until the next failing call on this thread. */
BRICKFMT_STREAM_API const char* brickfmt_stream_last_error(void);

/* "0.1.0": the library's version. */
BRICKFMT_STREAM_API const char* brickfmt_stream_library_version(void);

#ifdef __cplusplus
}
#endif

#endif /* BRICKFMT_STREAM_H */
