"""Linux process settings through prctl(2) (no rclpy)."""

from __future__ import annotations

import ctypes

#: Signal the kernel sends this process when its parent dies.
PR_SET_PDEATHSIG = 1
#: Timer slack of the calling thread (and of the threads it starts later), ns.
PR_SET_TIMERSLACK = 29


def prctl(option: int, value: int) -> bool:
    """prctl(option, value); False where it fails or is not available (not Linux)."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(option, ctypes.c_ulong(value), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False
