"""A study on a dask cluster: models x resolutions x cases x quantities, every point a task.

The study is declared as a dict with the layout of a TOML study file (see
examples/study_small.toml): omega_1 and the instability threshold of the modal model for
several N, at two levels, with and without gravity. ``scheduler="local"`` starts a dask
LocalCluster of ``n_workers`` processes; pass ``"tcp://HOST:8786"`` to send the same
points to a running cluster. Every finished point is written to the result store at once
(keyed by the hash of its inputs), so running the study again recomputes nothing.

Run: python examples/dask_study.py   (needs the ``distributed`` extra: pip install .[distributed])
"""

from verification import Study, run_study


def main(
    Ns: str = "2:6",
    levels=(0.15, 0.20),
    scheduler: str = "local",
    n_workers: int = 2,
    cache: str = "results/cache",
):
    """Run the study and print its rows; returns the
    :class:`verification.study.StudyResult`.

    Parameters
    ----------
    Ns : the modal modes, a range "A:B", a list or one value.
    levels : RMS base accelerations in g.
    scheduler : "local" (a LocalCluster) or the address of a dask scheduler.
    n_workers : workers of the LocalCluster.
    cache : the result store of the points.
    """
    study = Study.from_dict(
        {
            "name": "dask_example",
            "quantities": ["omega1", "threshold"],
            "models": ["modal"],
            "resolution": {"N": Ns, "steps_per_period": [32]},
            "cases": {"levels": list(levels), "gravity": [True, False]},
            "run": {"cache": cache},
        }
    )
    result = run_study(study, scheduler=scheduler, max_workers=n_workers, progress=False)
    print(
        f"{result.message}: {result.n_points} points, {result.n_computed} computed, "
        f"{result.n_cached} from the store, {result.wall_time:.1f} s"
    )
    for row in result.rows:
        value = row["value"]
        shown = (
            f"{value:.6f}"
            if isinstance(value, float)
            else f"{value['level']:.5f} g RMS"
            if isinstance(value, dict)
            else row["error"]
        )
        print(
            f"  {row['quantity']:9s} N={row['N']:2d} level={row['level']:.2f} "
            f"gravity={row['gravity']!s:5s} {shown}"
        )
    return result


if __name__ == "__main__":
    main()
