"""Distributed runs of the explicit solver: `mpiexec -n N python -m continuum run CASE_DIR`
(docs/parallel.md).  partition: METIS (or coordinate bisection) element partition and each
rank's piece; exchange: the shared nodes' force sums; distributed: the run itself.

Nothing here imports mpi4py until a run has more than one rank: launched_ranks reads the world
size from the environment the launcher sets (MPICH's Hydra: PMI_SIZE; Open MPI:
OMPI_COMM_WORLD_SIZE), so a serial run never initialises MPI.
"""
import os
import sys

SIZE_VARIABLES = ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE")


def launched_ranks():
    """The number of ranks the launcher started (1 without a launcher)."""
    for name in SIZE_VARIABLES:
        value = os.environ.get(name, "")
        if value.isdigit():
            return int(value)
    return 1


def main(a, report):
    """The distributed run of `python -m continuum run` (every rank): exit code 2 with a clear
    message when mpi4py is missing."""
    try:
        import mpi4py  # noqa: F401
    except ImportError:
        print(f"error: started as {launched_ranks()} MPI ranks, but mpi4py is not installed; install the "
              "project's [mpi] extra: pip install -e \".[mpi]\" (docs/parallel.md)", file=sys.stderr)
        return 2
    from .distributed import main as run_distributed
    return run_distributed(a, report)
