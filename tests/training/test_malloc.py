"""`reuse_freed_memory` really moves large allocations off mmap (glibc's own count of mmapped
blocks), checked in fresh interpreters so this test process keeps its allocator."""

from __future__ import annotations

import platform
import subprocess
import sys

import pytest

PROBE = """
import ctypes, ctypes.util, sys
from giveway.training.malloc import reuse_freed_memory
applied = reuse_freed_memory() if sys.argv[1] == "on" else False
libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
class Info(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in
        "arena ordblks smblks hblks hblkhd usmblks fsmblks uordblks fordblks keepcost".split()]
libc.mallinfo2.restype = Info
libc.malloc.restype = ctypes.c_void_p
before = libc.mallinfo2().hblks
block = libc.malloc(64 << 20)  # above glibc's largest mmap threshold (32 MB)
print(int(applied), libc.mallinfo2().hblks - before)
"""


def _probe(mode: str) -> tuple[int, int]:
    out = subprocess.run(
        [sys.executable, "-c", PROBE, mode], capture_output=True, text=True, check=True
    ).stdout.split()
    return int(out[0]), int(out[1])


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="glibc's mallopt and mallinfo2")
def test_large_allocations_come_from_the_heap() -> None:
    assert _probe("off") == (0, 1)  # glibc's default: a 64 MB block is its own mapping
    assert _probe("on") == (1, 0)  # applied: no mapping, the heap serves it
