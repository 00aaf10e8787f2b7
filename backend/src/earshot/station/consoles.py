"""One open console's outgoing messages: a bounded queue that fusion never waits on.

Fusion (on worker threads) offers messages; the console's sender task (on the event loop)
takes them in order. A console that falls behind, its unsent messages past the bound,
loses the backlog and is marked stale: its sender asks the live session for a fresh
snapshot instead, so a slow browser costs it one snapshot and never slows fusion.
"""

from __future__ import annotations

import asyncio
import contextlib
import threading
from collections import deque
from collections.abc import Sequence

Message = str | bytes
"""A WebSocket message: JSON text or a binary grid frame."""


class Console:
    """The send queue of one WebSocket client."""

    def __init__(self, loop: asyncio.AbstractEventLoop, max_bytes: int, max_messages: int) -> None:
        """An empty queue whose sender runs on `loop`."""
        self._loop = loop
        self._max_bytes = max_bytes
        self._max_messages = max_messages
        self._lock = threading.Lock()
        self._queue: deque[Message] = deque()
        self._bytes = 0
        self._stale = False
        self._ready = asyncio.Event()
        self.snapshots_for_lag = 0
        """How many times the console fell behind and was sent a snapshot instead."""

    def offer(self, messages: Sequence[Message]) -> None:
        """Queue messages (any thread); past the bound, drop the backlog and mark stale."""
        with self._lock:
            if self._stale:
                return
            self._queue.extend(messages)
            self._bytes += sum(len(message) for message in messages)
            if self._bytes > self._max_bytes or len(self._queue) > self._max_messages:
                self._queue.clear()
                self._bytes = 0
                self._stale = True
                self.snapshots_for_lag += 1
        self._wake()

    def reset(self, messages: list[Message]) -> None:
        """Replace whatever is queued by these messages (a snapshot) and clear stale."""
        with self._lock:
            self._queue = deque(messages)
            self._bytes = sum(len(message) for message in messages)
            self._stale = False
        self._wake()

    async def take(self) -> list[Message] | None:
        """Wait for messages and take all that are queued; None when the console is stale."""
        while True:
            await self._ready.wait()
            self._ready.clear()
            with self._lock:
                if self._stale:
                    return None
                if self._queue:
                    taken = list(self._queue)
                    self._queue.clear()
                    self._bytes = 0
                    return taken

    def _wake(self) -> None:
        with contextlib.suppress(RuntimeError):  # a closed loop: the console is gone
            self._loop.call_soon_threadsafe(self._ready.set)
