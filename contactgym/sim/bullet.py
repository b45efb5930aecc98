"""pybullet and its per-client wrapper, imported and connected without the simulator's prints.

Two lines come from pybullet's C code, not from Python: ``pybullet build time: ...`` on stderr
when the module is first imported (once per process: every vector-env or Ray worker), and
``argv[0]=`` on stdout for every ``connect`` that is given an ``options`` string, which
``pybullet_utils``' ``BulletClient`` always passes (``options=""``). The import below runs with
file descriptor 2 pointed at a temporary file and writes back everything else it caught; the
client connects without options. Every other module of ``contactgym.sim`` imports pybullet from
here, so whichever comes first imports it quietly.
"""

from __future__ import annotations

import os
import sys
import tempfile

_BANNER = "pybullet build time:"


def _import_quietly():
    """``import pybullet`` with its build-time line dropped from stderr (file-descriptor level,
    where the C code writes). Anything else written meanwhile is written back; an exception
    propagates unchanged."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    try:
        if sys.stderr is not None:
            sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no usable stderr descriptor: nothing to hide it from
        import pybullet

        return pybullet
    with tempfile.TemporaryFile() as caught:
        os.dup2(caught.fileno(), 2)
        try:
            import pybullet
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            caught.seek(0)
            lines = caught.read().decode(errors="replace").splitlines(keepends=True)
            rest = "".join(line for line in lines if not line.startswith(_BANNER))
            if rest and sys.stderr is not None:
                sys.stderr.write(rest)
    return pybullet


pybullet = _import_quietly()

from pybullet_utils.bullet_client import BulletClient  # noqa: E402  (after the quiet import)


class Client(BulletClient):
    """``BulletClient`` (pybullet's functions bound to one client id) connected without the
    ``options`` string whose parsing prints ``argv[0]=``."""

    def __init__(self, connection_mode: int):
        # the attributes BulletClient's own __init__ sets, for its __getattr__ and __del__
        self._shapes = {}
        self._pid = os.getpid()
        self._client = pybullet.connect(connection_mode)


#: what pybullet raises (e.g. a call on a client whose GUI window was closed)
SimulatorError = pybullet.error
