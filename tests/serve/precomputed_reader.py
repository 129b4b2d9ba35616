"""An independent reader of Neuroglancer's "precomputed" volumes, written from
the published spec (neuroglancer src/datasource/precomputed/volume.md and
sharded.md), not from brick-serve's code: the info schema, chunk naming,
raw chunks in [x, y, z, channel] Fortran order, and the
neuroglancer_uint64_sharded_v1 format (compressed Morton chunk ids, identity
or MurmurHash3_x86_128 hash, shard index, minishard index)."""

import gzip
import struct

import numpy as np

DATA_TYPES = {"uint8": "<u1", "int8": "<i1", "uint16": "<u2", "int16": "<i2", "uint32": "<u4",
              "int32": "<i4", "uint64": "<u8", "float32": "<f4"}


class SpecError(AssertionError):
    pass


def check(cond, what):
    if not cond:
        raise SpecError(what)


def validate_info(info):
    """The info JSON schema of volume.md."""
    check(info.get("@type", "neuroglancer_multiscale_volume") == "neuroglancer_multiscale_volume", "@type")
    check(info["type"] in ("image", "segmentation"), "type")
    check(info["data_type"].lower() in DATA_TYPES, "data_type %r" % info["data_type"])
    check(info["data_type"] != "float32" or info["type"] == "image", "float32 only for image volumes")
    check(isinstance(info["num_channels"], int) and info["num_channels"] >= 1, "num_channels")
    check(info["type"] != "segmentation" or info["num_channels"] == 1, "segmentation has one channel")
    scales = info["scales"]
    check(isinstance(scales, list) and scales, "scales")
    prev = None
    for s in scales:
        check(isinstance(s["key"], str) and s["key"], "key")
        for f in ("size", "resolution"):
            check(len(s[f]) == 3, f)
        check(all(isinstance(v, int) and v >= 1 for v in s["size"]), "size")
        check(all(isinstance(v, (int, float)) and v > 0 for v in s["resolution"]), "resolution")
        vo = s.get("voxel_offset", [0, 0, 0])
        check(len(vo) == 3 and all(isinstance(v, int) for v in vo), "voxel_offset integers")
        check(isinstance(s["chunk_sizes"], list) and s["chunk_sizes"], "chunk_sizes")
        for cs in s["chunk_sizes"]:
            check(len(cs) == 3 and all(isinstance(v, int) and v >= 1 for v in cs), "chunk size")
        check(s["encoding"].lower() in ("raw", "jpeg", "compressed_segmentation", "png", "compresso", "jxl", "crackle"),
              "encoding")
        if "sharding" in s:
            check(len(s["chunk_sizes"]) == 1, "a sharded scale has one chunk size")
            sh = s["sharding"]
            check(sh["@type"] == "neuroglancer_uint64_sharded_v1", "sharding @type")
            check(sh["hash"] in ("identity", "murmurhash3_x86_128"), "hash")
            for f in ("preshift_bits", "minishard_bits", "shard_bits"):
                check(isinstance(sh[f], int) and 0 <= sh[f] <= 64, f)
            for f in ("minishard_index_encoding", "data_encoding"):
                check(sh.get(f, "raw") in ("raw", "gzip"), f)
        # "The x, y, and z resolution values must not decrease as the index into scales increases."
        if prev is not None:
            check(all(a <= b for a, b in zip(prev, s["resolution"])), "resolution must not decrease")
        prev = s["resolution"]


def grid_size(scale):
    cs = scale["chunk_sizes"][0]
    return [-(-scale["size"][d] // cs[d]) for d in range(3)]


def chunk_bounds(scale, g):
    """[begin_offset, end_offset) of grid cell g (volume.md, "Chunked representation")."""
    cs, size = scale["chunk_sizes"][0], scale["size"]
    vo = scale.get("voxel_offset", [0, 0, 0])
    begin = [vo[d] + g[d] * cs[d] for d in range(3)]
    end = [vo[d] + min((g[d] + 1) * cs[d], size[d]) for d in range(3)]
    return begin, end


def chunk_name(scale, g):
    b, e = chunk_bounds(scale, g)
    return "%d-%d_%d-%d_%d-%d" % (b[0], e[0], b[1], e[1], b[2], e[2])


def compressed_morton(g, grid):
    """volume.md, "Compressed morton code": for i from 0, for dim in x, y, z,
    if 2**i < grid_size[dim], output bit j := bit i of g[dim]."""
    code, j = 0, 0
    for i in range(64):
        for d in range(3):
            if (1 << i) < grid[d]:
                code |= ((g[d] >> i) & 1) << j
                j += 1
    return code


def _rotl32(x, r):
    return ((x << r) | (x >> (32 - r))) & 0xFFFFFFFF


def _fmix32(h):
    h ^= h >> 16
    h = (h * 0x85EBCA6B) & 0xFFFFFFFF
    h ^= h >> 13
    h = (h * 0xC2B2AE35) & 0xFFFFFFFF
    h ^= h >> 16
    return h


def murmurhash3_x86_128(data, seed=0):
    """MurmurHash3_x86_128 (Austin Appleby's reference algorithm), any length."""
    c1, c2, c3, c4 = 0x239B961B, 0xAB0E9789, 0x38B34AE5, 0xA1E38B93
    m = 0xFFFFFFFF
    h1 = h2 = h3 = h4 = seed
    nblocks = len(data) // 16
    for i in range(nblocks):
        k1, k2, k3, k4 = struct.unpack_from("<4I", data, 16 * i)
        k1 = (_rotl32((k1 * c1) & m, 15) * c2) & m
        h1 ^= k1
        h1 = (_rotl32(h1, 19) + h2) & m
        h1 = (h1 * 5 + 0x561CCD1B) & m
        k2 = (_rotl32((k2 * c2) & m, 16) * c3) & m
        h2 ^= k2
        h2 = (_rotl32(h2, 17) + h3) & m
        h2 = (h2 * 5 + 0x0BCAA747) & m
        k3 = (_rotl32((k3 * c3) & m, 17) * c4) & m
        h3 ^= k3
        h3 = (_rotl32(h3, 15) + h4) & m
        h3 = (h3 * 5 + 0x96CD1C35) & m
        k4 = (_rotl32((k4 * c4) & m, 18) * c1) & m
        h4 ^= k4
        h4 = (_rotl32(h4, 13) + h1) & m
        h4 = (h4 * 5 + 0x32AC3B17) & m
    tail = data[16 * nblocks:]
    k = [0, 0, 0, 0]
    for i, b in enumerate(tail):
        k[i // 4] |= b << (8 * (i % 4))
    if len(tail) > 12:
        h4 ^= (_rotl32((k[3] * c4) & m, 18) * c1) & m
    if len(tail) > 8:
        h3 ^= (_rotl32((k[2] * c3) & m, 17) * c4) & m
    if len(tail) > 4:
        h2 ^= (_rotl32((k[1] * c2) & m, 16) * c3) & m
    if len(tail) > 0:
        h1 ^= (_rotl32((k[0] * c1) & m, 15) * c2) & m
    n = len(data)
    h1 ^= n
    h2 ^= n
    h3 ^= n
    h4 ^= n
    h1 = (h1 + h2 + h3 + h4) & m
    h2 = (h2 + h1) & m
    h3 = (h3 + h1) & m
    h4 = (h4 + h1) & m
    h1, h2, h3, h4 = _fmix32(h1), _fmix32(h2), _fmix32(h3), _fmix32(h4)
    h1 = (h1 + h2 + h3 + h4) & m
    h2 = (h2 + h1) & m
    h3 = (h3 + h1) & m
    h4 = (h4 + h1) & m
    return struct.pack("<4I", h1, h2, h3, h4)


def _decode(encoding, data):
    return gzip.decompress(data) if encoding == "gzip" else data


def sharded_chunk(fetch, key, sharding, chunk_id):
    """sharded.md: the hashed id picks minishard and shard; the shard index gives the
    minishard index; that gives the chunk's [start, start + size). None if absent."""
    shifted = chunk_id >> sharding["preshift_bits"]
    if sharding["hash"] == "identity":
        hashed = shifted
    else:
        hashed = struct.unpack("<Q", murmurhash3_x86_128(struct.pack("<Q", shifted))[:8])[0]
    mb, sb = sharding["minishard_bits"], sharding["shard_bits"]
    minishard = hashed & ((1 << mb) - 1)
    shard = (hashed >> mb) & ((1 << sb) - 1)
    name = format(shard, "x").rjust(-(-sb // 4), "0") + ".shard"
    data = fetch(key + "/" + name)
    if data is None:
        return None
    index_end = (1 << mb) * 16
    start, end = struct.unpack_from("<QQ", data, minishard * 16)
    if start == end:
        return None
    mi = _decode(sharding.get("minishard_index_encoding", "raw"), data[index_end + start:index_end + end])
    check(len(mi) % 24 == 0, "minishard index length")
    n = len(mi) // 24
    a = np.frombuffer(mi, dtype="<u8").reshape(3, n)
    ids = np.cumsum(a[0])
    pos = index_end
    for i in range(n):
        pos += int(a[1, i])
        size = int(a[2, i])
        if int(ids[i]) == chunk_id:
            return _decode(sharding.get("data_encoding", "raw"), data[pos:pos + size])
        pos += size
    return None


def read_scale(fetch, info, index):
    """The whole scale as an array indexed [x, y, z, channel]."""
    scale = info["scales"][index]
    check(scale["encoding"] == "raw", "this reader decodes raw chunks")
    dtype = np.dtype(DATA_TYPES[info["data_type"].lower()])
    channels = info["num_channels"]
    size = scale["size"]
    vo = scale.get("voxel_offset", [0, 0, 0])
    out = np.zeros((size[0], size[1], size[2], channels), dtype=dtype)
    grid = grid_size(scale)
    for gz in range(grid[2]):
        for gy in range(grid[1]):
            for gx in range(grid[0]):
                g = (gx, gy, gz)
                if "sharding" in scale:
                    data = sharded_chunk(fetch, scale["key"], scale["sharding"], compressed_morton(g, grid))
                else:
                    data = fetch(scale["key"] + "/" + chunk_name(scale, g))
                check(data is not None, "chunk %r of scale %s missing" % (g, scale["key"]))
                b, e = chunk_bounds(scale, g)
                shape = [e[d] - b[d] for d in range(3)] + [channels]
                check(len(data) == int(np.prod(shape)) * dtype.itemsize,
                      "raw chunk %r has %d bytes, want %d" % (g, len(data), int(np.prod(shape)) * dtype.itemsize))
                # "[x, y, z, channel] Fortran order (i.e. consecutive x values are contiguous)"
                chunk = np.frombuffer(data, dtype=dtype).reshape(shape, order="F")
                out[b[0] - vo[0]:e[0] - vo[0], b[1] - vo[1]:e[1] - vo[1], b[2] - vo[2]:e[2] - vo[2], :] = chunk
    return out
