"""Writing output files all or nothing (no partial file, no temporary left behind)."""

from __future__ import annotations

import os
import tempfile

# Signals this process received while a command ran (see ``cli.main``). A signal's exception
# can be swallowed where it lands (a library that catches and retries, a finalizer), and the
# run would then finish and write as if nothing came: the writer checks this first.
signalled: list[int] = []


class Signalled(BaseException):
    """SIGTERM (or a signal noted in ``signalled``) raised where the process is, so that
    temporaries are cleaned like on Ctrl-C; ``signum`` says which."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def stop_if_signalled() -> None:
    """Raise ``Signalled`` where a signal came whose exception was lost: called between
    stages, between a build's recipes and before any rename."""
    if signalled:
        raise Signalled(signalled[0])


def write_together(files: dict) -> None:
    """Write {path: bytes} all or nothing: every file to a temporary beside it, then all
    renamed; on any failure or signal the temporaries go and no target is touched."""
    temps = []
    try:
        for path, data in files.items():
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=str(path.parent) or ".")
            temps.append((tmp, path))
            with os.fdopen(fd, "wb") as f:
                f.write(data)
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
        # The renames as one step: SIGINT / SIGTERM wait until all are done (else a signal
        # between two renames left a glb without its report).
        blocked = _block_signals()
        try:
            stop_if_signalled()
            for tmp, path in temps:
                os.replace(tmp, path)
        finally:
            _unblock_signals(blocked)
    except BaseException:
        for tmp, _ in temps:
            if os.path.exists(tmp):
                os.unlink(tmp)
        raise


def _block_signals():
    """Block SIGINT and SIGTERM in this thread; returns what to restore (None where the
    platform has no signal masks)."""
    import signal
    if not hasattr(signal, "pthread_sigmask"):
        return None
    return signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})


def _unblock_signals(previous) -> None:
    """Restore the mask; a signal that came while blocked is delivered now."""
    import signal
    if previous is not None:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)
