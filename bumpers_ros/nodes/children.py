"""Child processes that die with their parent, also on ``kill -9`` (issue 7, item 13).

A child started with ``preexec_fn=die_with_parent`` asks the Linux kernel (``prctl
PR_SET_PDEATHSIG``) to send it SIGTERM when the thread that forked it ends, whatever ended
it; a SIGKILLed bringup or task scheduler then leaves no orphan publishing ``/clock``. On
other systems it does nothing (there the parent's clean shutdown still stops the children).
"""

import contextlib
import ctypes
import ctypes.util
import os
import signal
import sys
from typing import Iterator

PR_SET_PDEATHSIG = 1


def _load_prctl():
    """Find libc's prctl in the parent: the forked child must not dlopen (locks, threads)."""
    if not sys.platform.startswith('linux'):
        return None
    try:
        return ctypes.CDLL(ctypes.util.find_library('c') or 'libc.so.6', use_errno=True).prctl
    except (OSError, AttributeError):
        return None


_PRCTL = _load_prctl()
_PARENT = os.getpid()                   # the process that imported this module forks the children


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def die_with_parent(sig: int = signal.SIGTERM) -> None:
    """In a forked child before exec: have the kernel send ``sig`` when the parent dies.

    The child also takes signals again that its parent blocked while it forked
    (:func:`stop_signals_held`): a blocked mask outlives exec.
    """
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)
    if _PRCTL is None:
        return
    _PRCTL(PR_SET_PDEATHSIG, int(sig), 0, 0, 0)
    if os.getppid() != _PARENT:         # the parent died before prctl took effect
        os.kill(os.getpid(), sig)


@contextlib.contextmanager
def stop_signals_held() -> Iterator[None]:
    """Hold Ctrl-C and SIGTERM while a child starts and is recorded, then take them.

    A stop signal that came while ``Popen`` waited for the exec would leave a started child
    the parent never recorded, so never stopped.
    """
    old = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def ignore_stop_signals() -> None:
    """Ignore Ctrl-C and SIGTERM from now on: a stop under way must not be cut short."""
    for sig in STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)


def describe_exit(code: int) -> str:
    """Say how a child ended: ``exit code 2`` or ``killed by signal 9 (SIGKILL)``."""
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = 'unknown'
        return f'killed by signal {-code} ({name})'
    return f'exit code {code}'
