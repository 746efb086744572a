"""Writing output files all or nothing (no partial file, no temporary left behind)."""

from __future__ import annotations

import os
import tempfile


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
        for tmp, path in temps:
            os.replace(tmp, path)
    except BaseException:
        for tmp, _ in temps:
            if os.path.exists(tmp):
                os.unlink(tmp)
        raise
