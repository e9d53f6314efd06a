"""The Dask adapter of ``mplib build --scheduler tcp://HOST:PORT`` (needs ``mplib[cluster]``).

The same tasks as the local process pool go to an existing ``dask.distributed`` cluster
(started by the user with ``dask scheduler`` and ``dask worker tcp://HOST:PORT``; mplib never
starts a server). A worker lost mid-task is the scheduler's to handle: it runs the task again
on another worker. This is the only module that imports dask.
"""

from __future__ import annotations

from typing import Any

from mplib.errors import MplibError
from mplib.families.executor import outcome_of

CONNECT_TIMEOUT_S = 10.0
"""How long to wait for the scheduler to answer [s]."""


class DaskExecutor:
    """Runs task calls on a dask.distributed cluster through a ``Client``."""

    def __init__(self, client) -> None:
        self.client = client
        self.workers = max(1, sum(w.get("nthreads", 1) for w in
                                  client.scheduler_info()["workers"].values()))
        self._tickets: dict[str, int] = {}
        self._done: Any = None  # a distributed.as_completed, made with the first future

    @classmethod
    def connect(cls, address: str) -> DaskExecutor:
        """Connect to the scheduler at ``address`` (``tcp://HOST:PORT``).

        Raises
        ------
        MplibError
            dask is not installed, or no scheduler answers at the address.
        """
        try:
            from distributed import Client
        except ImportError:
            raise MplibError("--scheduler: needs dask and distributed: pip install "
                             "'mplib[cluster]'") from None
        if not address.startswith(("tcp://", "tls://", "inproc://")):
            raise MplibError(f"--scheduler: expected tcp://HOST:PORT, found {address!r}")
        try:
            client = Client(address, timeout=CONNECT_TIMEOUT_S)
        except OSError as exc:
            raise MplibError(f"--scheduler {address}: no Dask scheduler answers ({exc})"
                             ) from None
        return cls(client)

    def submit(self, fn, args) -> int:
        from distributed import as_completed

        future = self.client.submit(fn, *args, pure=False)
        ticket = len(self._tickets)
        self._tickets[future.key] = ticket
        if self._done is None:
            self._done = as_completed([future])
        else:
            self._done.add(future)
        return ticket

    def next_done(self):
        future = next(self._done)
        return outcome_of(self._tickets[future.key], future)

    def close(self) -> None:
        self.client.close()
