"""The PyBullet client of one run: connected on entry, disconnected on the way out.

Why a context manager: a run that fails in any stage, or is interrupted, must still release its
physics server; the pipeline owns the client but does not touch pybullet itself.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import pybullet as pb


@contextlib.contextmanager
def physics_client(gui: bool = False) -> Iterator[int]:
    """A client id (DIRECT, or the GUI for a user at a desktop), disconnected on exit."""
    client = pb.connect(pb.GUI if gui else pb.DIRECT)
    try:
        yield client
    finally:
        if pb.isConnected(client):
            pb.disconnect(client)


#: What PyBullet raises when the physics server fails (a lost connection, a failed call).
PhysicsError = pb.error
