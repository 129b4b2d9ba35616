"""Sizes such as "512MiB": the same units as the tools' --memory (K, M, G, T with
optional B or iB, all powers of 1024), or a plain number of bytes."""

import re

_UNITS = {"": 1, "b": 1, "k": 2**10, "kb": 2**10, "kib": 2**10, "m": 2**20, "mb": 2**20, "mib": 2**20,
          "g": 2**30, "gb": 2**30, "gib": 2**30, "t": 2**40, "tb": 2**40, "tib": 2**40}


def parse_size(size):
    """Bytes for an int or a size string; ValueError for anything else."""
    if isinstance(size, bool):
        raise TypeError("a size is a number of bytes or a string like '512MiB'")
    if isinstance(size, int):
        if size < 0:
            raise ValueError(f"a size cannot be negative, got {size}")
        return size
    if not isinstance(size, str):
        raise TypeError(f"a size is a number of bytes or a string like '512MiB', got {type(size).__name__}")
    m = re.fullmatch(r"\s*([0-9]+(?:\.[0-9]*)?|\.[0-9]+)\s*([A-Za-z]*)\s*", size)
    if not m or m.group(2).lower() not in _UNITS:
        raise ValueError(f"a size is a number of bytes or a string like '512MiB', got {size!r}")
    return int(float(m.group(1)) * _UNITS[m.group(2).lower()])
