"""Process-level settings every job applies first."""

from __future__ import annotations

import os
import platform
import sys
from pathlib import Path
from typing import Any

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
    deterministic_torch(torch)


def deterministic_torch(torch) -> None:
    """The GPU side of the numerics setting: deterministic kernels (warn where an op
    has none), cuDNN without autotuning. Same bytes on the same GPU model, driver
    and library versions; across GPU models nothing is promised (README, "Did my
    run reproduce?"). CUBLAS_WORKSPACE_CONFIG is set with the CPU pins, before CUDA
    can start."""
    torch.use_deterministic_algorithms(True, warn_only=True)
    torch.backends.cudnn.deterministic = True
    torch.backends.cudnn.benchmark = False


# -- CPU numerics --------------------------------------------------------------
# PyTorch picks its vector kernels (ATen), MKL and oneDNN their GEMM code paths from
# the CPU, so an AVX-512 machine trains different adapter bytes from the same seed
# than an AVX2 one. Every process that imports `coralplan` (each `python -m
# coralplan.<stage>`, Snakemake itself through workflow/common.smk, whose jobs
# inherit its environment, pytest, a script) sets one level here, before torch can
# be imported: AVX2, which every x86-64 CPU of the last decade has. MKL_CBWR=AVX2
# rather than COMPATIBLE: it equals the unpinned default on an AVX2-only CPU (so the
# default run's tables there do not move) and keeps vectorised GEMM; COMPATIBLE
# (SSE2 paths) is slower and gives other bytes than every AVX2 machine.
NUMERICS_LEVEL = "avx2"
NUMERICS_ENV = {
    "ATEN_CPU_CAPABILITY": "avx2",
    "MKL_CBWR": "AVX2",
    "ONEDNN_MAX_CPU_ISA": "AVX2",
    "DNNL_MAX_CPU_ISA": "AVX2",  # oneDNN before 2.x reads this name
    # numpy's own SIMD loops (exp, log, sin, ...) stop at AVX2 too (names of numpy 2.4's
    # dispatch groups; read when numpy is imported, after coralplan).
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",
}
# `CORALPLAN_CPU_NUMERICS=native` leaves the libraries their own choice (the pin's
# benchmark compares both); results made so say so in their provenance.
NUMERICS_SWITCH = "CORALPLAN_CPU_NUMERICS"


def cpu_info() -> dict[str, Any]:
    """CPU model and the vector extensions the pin depends on (Linux /proc/cpuinfo;
    elsewhere the model only)."""
    model, flags = platform.processor() or platform.machine(), set()
    try:
        text = Path("/proc/cpuinfo").read_text(encoding="utf-8", errors="replace")
    except OSError:
        text = ""
    for line in text.splitlines():
        key, _, value = line.partition(":")
        key = key.strip()
        if key == "model name":
            model = value.strip()
        elif key == "flags":
            flags = set(value.split())
        if flags and key == "":  # end of the first processor's block
            break
    return {
        "model": model,
        "machine": platform.machine(),
        "avx2": "avx2" in flags,
        "avx512": any(f.startswith("avx512") for f in flags),
    }


def _x86_64() -> bool:
    return platform.machine().lower() in ("x86_64", "amd64")


def pin_numerics() -> str:
    """Set the CPU numerics level in os.environ; return the level in force.

    `avx2` when pinned; `native` when opted out; `unpinned (no AVX2)` on a CPU
    without AVX2 or not x86-64 (ATen would run AVX2 kernels it cannot execute).
    """
    # cuBLAS's deterministic workspace (CUDA jobs; read when CUDA starts, unused on CPU).
    os.environ.setdefault("CUBLAS_WORKSPACE_CONFIG", ":4096:8")
    if os.environ.get(NUMERICS_SWITCH, "").lower() == "native":
        return "native"
    if not (_x86_64() and cpu_info()["avx2"]):
        # Pins inherited from a parent on another machine (a cluster's login node)
        # would make ATen run AVX2 kernels this CPU cannot execute.
        for key, value in NUMERICS_ENV.items():
            if os.environ.get(key) == value:
                del os.environ[key]
        return "unpinned (no AVX2)"
    os.environ.update(NUMERICS_ENV)
    return NUMERICS_LEVEL


def numerics() -> dict[str, Any]:
    """The numerics setting this process runs under, for provenance stamps."""
    level = NUMERICS_LEVEL
    if os.environ.get(NUMERICS_SWITCH, "").lower() == "native":
        level = "native"
    elif any(os.environ.get(k) != v for k, v in NUMERICS_ENV.items()):
        level = "unpinned (no AVX2)" if not cpu_info()["avx2"] else "other"
    out = {"level": level, **{k: os.environ.get(k, "") for k in NUMERICS_ENV}}
    torch = sys.modules.get("torch")
    if torch is not None:  # what ATen really dispatches to (reported by torch itself)
        try:
            out["torch_cpu_capability"] = torch.backends.cpu.get_cpu_capability()
        except AttributeError:
            pass
    return out
