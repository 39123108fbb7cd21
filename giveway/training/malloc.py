"""Keep freed memory in the process for reuse (glibc), so big tensors are not faulted in afresh.

glibc serves every allocation above its mmap threshold (32 MB at most) with a fresh `mmap`
and unmaps it on `free`; PyTorch's CPU allocator calls `malloc` directly, so each PPO
minibatch's large temporaries (2,048 maps as float32 are 52 MB) were zero-filled by the kernel
page by page, every time. Measured on an AMD EPYC, 2 cores (README, "Performance"): those maps'
uint8 -> float32 conversion 21.9 -> 2.9 ms, the update 1.09-1.37x, training 1.02-1.19x end
to end. Only where the memory comes from changes, not the arithmetic: a seed's run on one
machine is the same.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import sys

# glibc's mallopt parameters (malloc.h)
M_TRIM_THRESHOLD = -1
M_MMAP_MAX = -4
TRIM_THRESHOLD = 2**31 - 1  # bytes of free heap top kept before any is handed back


def reuse_freed_memory() -> bool:
    """Serve large allocations from the heap and keep freed heap memory for reuse (glibc's
    `mallopt`: no mmapped blocks, a trim threshold of 2 GiB). The peak resident memory stays
    held (training: 1.39 -> 1.48 GB). Returns whether it was applied: False off Linux or
    where the C library has no `mallopt` that accepts these (not glibc)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
    except OSError:
        return False
    mallopt = getattr(libc, "mallopt", None)
    if mallopt is None:
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    return bool(mallopt(M_MMAP_MAX, 0)) and bool(mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))
