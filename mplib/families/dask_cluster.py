"""The Dask adapter of ``mplib build --scheduler tcp://HOST:PORT`` (needs ``mplib-agile[cluster]``).

The same tasks as the local process pool go to an existing ``dask.distributed`` cluster
(started by the user with ``dask scheduler`` and ``dask worker tcp://HOST:PORT``; mplib never
starts a server). A worker lost mid-task is the scheduler's to handle: it runs the task again
on another worker. A scheduler with no worker yet is waited for, up to a timeout, saying so.
This is the only module that imports dask.
"""

from __future__ import annotations

import logging
from typing import Any

from mplib.errors import MplibError
from mplib.families.executor import outcome_of

log = logging.getLogger(__name__)

CONNECT_TIMEOUT_S = 10.0
"""How long to wait for the scheduler to answer [s]."""

WORKER_TIMEOUT_S = 60.0
"""How long to wait for a first worker at a scheduler that has none [s] (the default of
``mplib build --scheduler-timeout``)."""


class DaskExecutor:
    """Runs task calls on a dask.distributed cluster through a ``Client``."""

    def __init__(self, client) -> None:
        self.client = client
        self.workers = max(1, sum(w.get("nthreads", 1) for w in
                                  client.scheduler_info()["workers"].values()))
        self._tickets: dict[str, int] = {}
        self._done: Any = None  # a distributed.as_completed, made with the first future

    @classmethod
    def connect(cls, address: str, worker_timeout: float = WORKER_TIMEOUT_S) -> DaskExecutor:
        """Connect to the scheduler at ``address`` (``tcp://HOST:PORT``, or ``tls://`` with
        a TLS configuration in dask's config), and wait up to ``worker_timeout`` [s] for a
        worker if it has none.

        Raises
        ------
        MplibError
            dask is not installed, the address is malformed, ``tls://`` has no
            configuration, no scheduler answers at the address, or no worker joined in
            time.
        """
        try:
            from distributed import Client
        except ImportError:
            raise MplibError("--scheduler: needs dask and distributed: pip install "
                             "'mplib-agile[cluster]'") from None
        security = _check_address(address)
        try:
            client = Client(address, timeout=CONNECT_TIMEOUT_S, security=security)
        except (OSError, ValueError, TypeError) as exc:
            raise MplibError(f"--scheduler {address}: no Dask scheduler answers ("
                             f"{' '.join(str(exc).split())})") from None
        try:
            _wait_for_a_worker(client, address, worker_timeout)
            executor = cls(client)
        except BaseException:
            client.close()
            raise
        log.info("--scheduler %s: %d worker(s) with %d thread(s) in all", address,
                 len(client.scheduler_info()["workers"]), executor.workers)
        return executor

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

    def close(self, cancel: bool = False) -> None:
        """Close the client: the scheduler then drops its tasks (those running end on their
        workers, unused), cancelled or not."""
        self.client.close()


def _check_address(address: str):
    """The :class:`distributed.security.Security` to connect with; refuses (one line) an
    address that is not ``SCHEME://HOST:PORT``, and ``tls://`` with no TLS configuration."""
    from distributed.comm import parse_address
    from distributed.comm.addressing import parse_host_port
    from distributed.security import Security

    if not address.startswith(("tcp://", "tls://", "inproc://")):
        raise MplibError(f"--scheduler: expected tcp://HOST:PORT, found {address!r}")
    scheme, location = parse_address(address)
    security = Security()
    if scheme == "inproc":
        return security
    try:
        parse_host_port(location)
    except ValueError:
        raise MplibError(f"--scheduler {address}: expected {scheme}://HOST:PORT (the port is "
                         "missing; dask scheduler prints its address, e.g. tcp://HOST:8786)"
                         ) from None
    if scheme == "tls" and security.get_connection_args("client")["ssl_context"] is None:
        raise MplibError(f"--scheduler {address}: tls:// needs a TLS configuration (dask "
                         "config distributed.comm.tls: ca-file, client.cert and client.key, "
                         "e.g. DASK_DISTRIBUTED__COMM__TLS__CA_FILE); none is set")
    return security


def _wait_for_a_worker(client, address: str, timeout: float) -> None:
    if client.scheduler_info()["workers"]:
        return
    log.info("--scheduler %s: the scheduler has 0 workers; waiting up to %g s for one "
             "(start one with: dask worker %s)", address, timeout, address)
    try:
        client.wait_for_workers(1, timeout=timeout)
    except TimeoutError:
        raise MplibError(f"--scheduler {address}: no worker joined the scheduler in {timeout:g} "
                         "s (--scheduler-timeout); nothing was built") from None
