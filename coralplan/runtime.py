"""Process-level settings every job applies first."""

from __future__ import annotations

import os
import sys

from threadpoolctl import threadpool_limits


def pin_threads(n: int) -> None:
    """Pin BLAS/OpenMP/torch threads so results do not depend on the machine.

    The environment reaches the libraries loaded later; `threadpool_limits`
    pins the BLAS/OpenMP pools loaded already (numpy's, once a command's
    modules are imported). torch is pinned only if this process imported it
    already (importing it costs seconds in jobs that do not need it).
    """
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "LP_NUM_THREADS"):
        os.environ[var] = str(n)
    threadpool_limits(n)
    torch = sys.modules.get("torch")
    if torch is None:
        return
    torch.set_num_threads(n)
    try:
        torch.set_num_interop_threads(1)
    except RuntimeError:  # may be set only once per process
        pass
