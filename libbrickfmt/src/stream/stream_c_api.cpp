// The C ABI of brickfmt/stream.h over StreamWriter: argument checks, status codes, the
// thread's last message, and no exception ever crossing into the caller.
#include <cmath>
#include <exception>
#include <memory>
#include <new>
#include <string>

#include "brickfmt/stream.h"
#include "brickfmt/version.hpp"
#include "stream/stream_writer.hpp"

struct brickfmt_stream_options {
  brickfmt::detail::StreamSettings settings;
};

struct brickfmt_stream {
  std::unique_ptr<brickfmt::detail::StreamWriter> writer;
};

namespace {

using brickfmt::Status;

thread_local std::string t_last_error;

static_assert(sizeof(brickfmt_volume) == 80, "the Fortran module mirrors this layout");
static_assert(BRICKFMT_CANCELLED == static_cast<int>(brickfmt::ErrorCode::kCancelled));
static_assert(BRICKFMT_INTERNAL == static_cast<int>(brickfmt::ErrorCode::kInternal));
static_assert(BRICKFMT_F64 == static_cast<int>(brickfmt::VoxelType::kF64));

int report(const Status& s) {
  if (s.is_ok()) return BRICKFMT_OK;
  t_last_error = s.message();
  return static_cast<int>(s.code());
}

int fail(int code, const std::string& message) {
  t_last_error = message;
  return code;
}

// Runs `body`, turning anything thrown into a status: the ABI never lets one through.
template <class Body>
int guarded(const char* what, Body body) noexcept {
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return fail(BRICKFMT_OUT_OF_MEMORY, std::string(what) + ": out of memory");
  } catch (const std::exception& e) {
    return fail(BRICKFMT_INTERNAL, std::string(what) + ": internal error: " + e.what());
  } catch (...) {
    return fail(BRICKFMT_INTERNAL, std::string(what) + ": internal error");
  }
}

}  // namespace

extern "C" {

brickfmt_stream_options* brickfmt_stream_options_new(void) { return new (std::nothrow) brickfmt_stream_options(); }

int brickfmt_stream_options_set(brickfmt_stream_options* options, const char* key, const char* value) {
  return guarded("brickfmt_stream_options_set", [&] {
    if (!options || !key || !value) return fail(BRICKFMT_INVALID_ARGUMENT, "options_set: a null argument");
    return report(brickfmt::detail::set_stream_setting(options->settings, key, value));
  });
}

int brickfmt_stream_options_parse(brickfmt_stream_options* options, const char* list) {
  return guarded("brickfmt_stream_options_parse", [&] {
    if (!options || !list) return fail(BRICKFMT_INVALID_ARGUMENT, "options_parse: a null argument");
    return report(brickfmt::detail::parse_stream_settings(options->settings, list));
  });
}

void brickfmt_stream_options_free(brickfmt_stream_options* options) { delete options; }

}  // extern "C"

namespace {

// The C description → the library's. Errors: kInvalidArgument.
brickfmt::Result<brickfmt::VolumeDesc> to_volume(const brickfmt_volume& v) {
  if (v.type < 0 || v.type > BRICKFMT_F64) {
    return brickfmt::invalid_argument("voxel type " + std::to_string(v.type) +
                                      " is not one of BRICKFMT_U8 (0) .. BRICKFMT_F64 (9)");
  }
  brickfmt::VolumeDesc desc;
  desc.type = static_cast<brickfmt::VoxelType>(v.type);
  desc.components = v.components;
  const bool default_spacing = v.spacing[0] == 0 && v.spacing[1] == 0 && v.spacing[2] == 0;
  for (int a = 0; a < 3; ++a) {
    desc.dims[a] = v.dims[a];
    desc.spacing[a] = default_spacing ? 1.0 : v.spacing[a];
    desc.origin[a] = v.origin[a];
  }
  return desc;
}

const brickfmt::detail::StreamSettings& settings_of(const brickfmt_stream_options* options) {
  static const brickfmt::detail::StreamSettings defaults;
  return options ? options->settings : defaults;
}

}  // namespace

extern "C" {

int brickfmt_stream_check(const char* pattern, const brickfmt_volume* volume, const brickfmt_stream_options* options) {
  return guarded("brickfmt_stream_check", [&] {
    if (!pattern || !volume) return fail(BRICKFMT_INVALID_ARGUMENT, "stream_check: a null argument");
    auto desc = to_volume(*volume);
    if (!desc) return report(desc.status());
    return report(brickfmt::detail::StreamWriter::check(pattern, *desc, settings_of(options)));
  });
}

int brickfmt_stream_open(const char* pattern, const brickfmt_volume* volume, const brickfmt_stream_options* options,
                         brickfmt_stream** out) {
  return guarded("brickfmt_stream_open", [&] {
    if (out) *out = nullptr;
    if (!pattern || !volume || !out) return fail(BRICKFMT_INVALID_ARGUMENT, "stream_open: a null argument");
    auto desc = to_volume(*volume);
    if (!desc) return report(desc.status());
    auto writer = brickfmt::detail::StreamWriter::open(pattern, *desc, settings_of(options));
    if (!writer) return report(writer.status());
    auto* s = new brickfmt_stream();
    s->writer = std::move(*writer);
    *out = s;
    return static_cast<int>(BRICKFMT_OK);
  });
}

int brickfmt_stream_set_metadata(brickfmt_stream* stream, const char* key, const char* value) {
  return guarded("brickfmt_stream_set_metadata", [&] {
    if (!stream || !key || !value) return fail(BRICKFMT_INVALID_ARGUMENT, "set_metadata: a null argument");
    return report(stream->writer->set_metadata(key, value));
  });
}

int brickfmt_stream_begin_step(brickfmt_stream* stream, int64_t step, double time) {
  return brickfmt_stream_begin_step_path(stream, step, time, nullptr);
}

int brickfmt_stream_begin_step_path(brickfmt_stream* stream, int64_t step, double time, const char* path) {
  return guarded("brickfmt_stream_begin_step", [&] {
    if (!stream) return fail(BRICKFMT_INVALID_ARGUMENT, "begin_step: no stream");
    if (path && !*path) return fail(BRICKFMT_INVALID_ARGUMENT, "begin_step_path: an empty path");
    const std::string p = path ? path : "";
    return report(stream->writer->begin_step(step, time, path ? &p : nullptr));
  });
}

int brickfmt_stream_put_slab(brickfmt_stream* stream, uint64_t z0, uint64_t nz, const void* data, uint64_t nbytes,
                             unsigned flags) {
  return guarded("brickfmt_stream_put_slab", [&] {
    if (!stream) return fail(BRICKFMT_INVALID_ARGUMENT, "put_slab: no stream");
    if (flags > BRICKFMT_STREAM_BORROW) return fail(BRICKFMT_INVALID_ARGUMENT, "put_slab: unknown flags");
    return report(
        stream->writer->put_slab(z0, nz, static_cast<const std::byte*>(data), nbytes, flags == BRICKFMT_STREAM_BORROW));
  });
}

int brickfmt_stream_put_bytes(brickfmt_stream* stream, const void* data, uint64_t nbytes, unsigned flags) {
  return guarded("brickfmt_stream_put_bytes", [&] {
    if (!stream) return fail(BRICKFMT_INVALID_ARGUMENT, "put_bytes: no stream");
    if (flags > BRICKFMT_STREAM_BORROW) return fail(BRICKFMT_INVALID_ARGUMENT, "put_bytes: unknown flags");
    return report(
        stream->writer->put_bytes(static_cast<const std::byte*>(data), nbytes, flags == BRICKFMT_STREAM_BORROW));
  });
}

int brickfmt_stream_put_file(brickfmt_stream* stream, int fd, uint64_t offset, uint64_t nbytes) {
  return guarded("brickfmt_stream_put_file", [&] {
    if (!stream) return fail(BRICKFMT_INVALID_ARGUMENT, "put_file: no stream");
    return report(stream->writer->put_file(fd, offset, nbytes));
  });
}

int brickfmt_stream_put_block(brickfmt_stream* stream, const uint64_t origin[3], const uint64_t extent[3],
                              const void* data, uint64_t nbytes, unsigned flags) {
  return guarded("brickfmt_stream_put_block", [&] {
    if (!stream || !origin || !extent) return fail(BRICKFMT_INVALID_ARGUMENT, "put_block: a null argument");
    if (flags > BRICKFMT_STREAM_BORROW) return fail(BRICKFMT_INVALID_ARGUMENT, "put_block: unknown flags");
    return report(stream->writer->put_block({origin[0], origin[1], origin[2]}, {extent[0], extent[1], extent[2]},
                                            static_cast<const std::byte*>(data), nbytes,
                                            flags == BRICKFMT_STREAM_BORROW));
  });
}

int brickfmt_stream_end_step(brickfmt_stream* stream) {
  return guarded("brickfmt_stream_end_step", [&] {
    if (!stream) return fail(BRICKFMT_INVALID_ARGUMENT, "end_step: no stream");
    return report(stream->writer->end_step());
  });
}

int brickfmt_stream_abandon_step(brickfmt_stream* stream) {
  return guarded("brickfmt_stream_abandon_step", [&] {
    if (!stream) return fail(BRICKFMT_INVALID_ARGUMENT, "abandon_step: no stream");
    return report(stream->writer->abandon_step());
  });
}

int brickfmt_stream_wait(brickfmt_stream* stream) {
  return guarded("brickfmt_stream_wait", [&] {
    if (!stream) return fail(BRICKFMT_INVALID_ARGUMENT, "wait: no stream");
    return report(stream->writer->wait());
  });
}

int brickfmt_stream_poll(brickfmt_stream* stream) {
  return guarded("brickfmt_stream_poll", [&] {
    if (!stream) return fail(BRICKFMT_INVALID_ARGUMENT, "poll: no stream");
    return report(stream->writer->poll());
  });
}

int brickfmt_stream_close(brickfmt_stream* stream) {
  if (!stream) return BRICKFMT_OK;
  const int rc = guarded("brickfmt_stream_close", [&] { return report(stream->writer->close()); });
  delete stream;  // the writer is closed: its destructor has nothing left to do
  return rc;
}

int brickfmt_stream_get_stats(brickfmt_stream* stream, brickfmt_stream_stats* out) {
  return guarded("brickfmt_stream_get_stats", [&] {
    if (!stream || !out) return fail(BRICKFMT_INVALID_ARGUMENT, "get_stats: a null argument");
    const brickfmt::detail::StreamStats s = stream->writer->stats();
    *out = {s.steps_written,    s.steps_failed,          s.bytes_in,     s.bytes_out, s.queue_bytes,
            s.queue_peak_bytes, s.producer_wait_seconds, s.build_seconds};
    return static_cast<int>(BRICKFMT_OK);
  });
}

const char* brickfmt_stream_last_error(void) { return t_last_error.c_str(); }

const char* brickfmt_stream_library_version(void) { return brickfmt::library_version(); }

}  // extern "C"
