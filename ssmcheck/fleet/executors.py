"""Where the fleet's tasks run: a dask.distributed Client (a LocalCluster or a scheduler),
or this process in order (the reference the others must match byte for byte).

Both offer submit(fn, *args, key) (futures among args are resolved first) and
wait_first(futures, timeout). A task whose worker dies is re-run elsewhere by the scheduler
(up to `distributed.scheduler.allowed-failures` times); `retries` re-runs a task that raised.
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future
from concurrent.futures import wait as cf_wait
from typing import Any, Protocol

from ..errors import UsageError

#: Seconds to reach a scheduler and to wait for its first worker.
CONNECT_TIMEOUT_S = 30.0
#: A task whose worker died is run again up to this many times before it is reported.
ALLOWED_FAILURES = 3


class Executor(Protocol):
    def submit(self, fn: Callable[..., Any], *args: Any, key: str) -> Any: ...

    def wait_first(self, futures: set[Any], timeout: float) -> tuple[set[Any], set[Any]]: ...

    def workers(self) -> list[str]: ...

    def on_worker(self, worker: str, fn: Callable[..., Any], *args: Any) -> Any: ...

    def describe(self) -> dict[str, Any]: ...


class InProcess:
    """Every task run at once, here, in submission order."""

    def submit(self, fn: Callable[..., Any], *args: Any, key: str) -> Future:
        future: Future = Future()
        resolved = [a.result() if isinstance(a, Future) else a for a in args]
        future.set_result(fn(*resolved))
        return future

    def wait_first(self, futures: set[Any], timeout: float) -> tuple[set[Any], set[Any]]:
        done, pending = cf_wait(futures, timeout=timeout, return_when=FIRST_COMPLETED)
        return set(done), set(pending)

    def workers(self) -> list[str]:
        return ["in-process"]

    def on_worker(self, worker: str, fn: Callable[..., Any], *args: Any) -> Future:
        return self.submit(fn, *args, key="probe")

    def describe(self) -> dict[str, Any]:
        return {"executor": "in-process", "workers": 1, "scheduler": None}


class Dask:
    """Tasks on a dask.distributed cluster through `client`."""

    def __init__(self, client: Any, retries: int = 2, kind: str = "dask") -> None:
        self.client = client
        self.retries = retries
        self.kind = kind

    def submit(self, fn: Callable[..., Any], *args: Any, key: str) -> Any:
        return self.client.submit(fn, *args, key=key, pure=False, retries=self.retries)

    def wait_first(self, futures: set[Any], timeout: float) -> tuple[set[Any], set[Any]]:
        from distributed import wait

        try:
            done, pending = wait(list(futures), timeout=timeout, return_when="FIRST_COMPLETED")
        except TimeoutError:
            return set(), set(futures)
        return set(done), set(pending)

    def workers(self) -> list[str]:
        return sorted(self.client.scheduler_info(n_workers=-1)["workers"])

    def on_worker(self, worker: str, fn: Callable[..., Any], *args: Any) -> Any:
        return self.client.submit(fn, *args, workers=[worker], allow_other_workers=False, pure=False)

    def describe(self) -> dict[str, Any]:
        return {
            "executor": self.kind,
            "workers": len(self.workers()),
            "scheduler": str(self.client.scheduler.address),
        }


@contextlib.contextmanager
def open_executor(scheduler: str | None, workers: int | None, retries: int = 2) -> Iterator[Executor]:
    """A Client on `scheduler`, else on a new LocalCluster of `workers` processes (1 thread
    each; default the core count), closed at the end."""
    import dask
    from distributed import Client, LocalCluster

    with dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES}):
        if scheduler is not None:
            try:
                client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
            except (OSError, TimeoutError) as exc:
                raise UsageError(f"cannot reach the Dask scheduler: {exc}", where=scheduler) from None
            with client:
                try:
                    client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
                except TimeoutError:
                    raise UsageError(
                        f"the Dask scheduler has no worker after {CONNECT_TIMEOUT_S:g} s", where=scheduler
                    ) from None
                yield Dask(client, retries, "scheduler")
            return
        n = workers or os.cpu_count() or 1
        with (
            LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            ) as cluster,
            Client(cluster) as client,
        ):
            yield Dask(client, retries, "local")
