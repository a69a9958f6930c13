"""Where the tasks of a study run: spawned local processes or a dask.distributed
cluster (a scheduler address, or a LocalCluster), behind one small interface:
``submit(task)``, ``first_completed(futures)``, ``finished(future)``, ``stop()``,
``close()`` and ``slots`` (how many tasks run at once).
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing

from physics.errors import BadInput


class LocalPool:
    """Spawned local processes (clean interpreters, no inherited threads)."""

    def __init__(self, max_workers: int):
        self.slots = max_workers
        self.pool = concurrent.futures.ProcessPoolExecutor(
            max_workers, mp_context=multiprocessing.get_context("spawn")
        )

    def submit(self, fn, *args):
        return self.pool.submit(fn, *args)

    @staticmethod
    def first_completed(futures) -> set:
        """The finished ones of ``futures``, once at least one has finished."""
        return concurrent.futures.wait(futures, return_when=concurrent.futures.FIRST_COMPLETED).done

    def stop(self) -> None:
        """Cancel what has not started and wait for what is running."""
        self.pool.shutdown(wait=True, cancel_futures=True)

    @staticmethod
    def finished(future) -> bool:
        return future.done() and not future.cancelled() and future.exception() is None

    def close(self) -> None:
        self.pool.shutdown(wait=True)


class DaskPool:
    """dask.distributed: a scheduler address, or "local" for a LocalCluster."""

    def __init__(self, scheduler: str, n_workers: int):
        try:
            from distributed import Client, LocalCluster
        except ImportError as err:
            raise BadInput(f"a dask scheduler needs dask.distributed: {err}") from None
        self.cluster = None
        if scheduler == "local":
            self.cluster = LocalCluster(
                n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=None
            )
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(scheduler, timeout="10s")
            except OSError as err:
                raise BadInput(f"cannot reach the dask scheduler {scheduler}: {err}") from None
        self.slots = max(sum(self.client.nthreads().values()), 1)

    def submit(self, fn, *args):
        return self.client.submit(fn, *args, pure=False)

    @staticmethod
    def first_completed(futures) -> set:
        """The finished ones of ``futures``, once at least one has finished."""
        from distributed import wait

        return wait(list(futures), return_when="FIRST_COMPLETED").done

    def stop(self) -> None:
        pass

    @staticmethod
    def finished(future) -> bool:
        return future.status == "finished"

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()
