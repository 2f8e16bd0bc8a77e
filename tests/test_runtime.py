"""The CPU numerics pin: set on import of coralplan, recorded in provenance."""

import os
import subprocess
import sys

import pytest

from coralplan.layout import REPO_ROOT
from coralplan.runtime import NUMERICS_ENV, NUMERICS_SWITCH, cpu_info, numerics

KEYS = sorted(NUMERICS_ENV)


def _env_after_import(**extra):
    """The pin variables a fresh `python -c 'import coralplan'` ends with."""
    env = {k: v for k, v in os.environ.items() if k not in NUMERICS_ENV and k != NUMERICS_SWITCH}
    env.update(extra, PYTHONPATH=str(REPO_ROOT))
    code = f"import os, coralplan; print([os.environ.get(k) for k in {KEYS!r}])"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    )
    return dict(zip(KEYS, eval(out.stdout), strict=True))  # noqa: S307 (our own print)


@pytest.mark.skipif(not cpu_info()["avx2"], reason="no AVX2 here: the pin does not apply")
def test_importing_coralplan_pins_the_numerics_before_torch_can_load():
    assert _env_after_import() == NUMERICS_ENV
    # The pin overrides a machine's own setting: the promise is one level everywhere.
    assert _env_after_import(ATEN_CPU_CAPABILITY="avx512")["ATEN_CPU_CAPABILITY"] == "avx2"


def test_native_leaves_the_libraries_their_choice():
    seen = _env_after_import(**{NUMERICS_SWITCH: "native"})
    assert all(v is None for v in seen.values())


def test_provenance_records_the_numerics_and_the_cpu():
    from coralplan.provenance import provenance

    prov = provenance({"data": {"source": "procedural"}})
    assert prov["numerics"] == numerics()
    assert set(prov["cpu"]) == {"model", "machine", "avx2", "avx512"}
    if cpu_info()["avx2"]:
        assert prov["numerics"]["level"] == "avx2"
        assert prov["numerics"]["MKL_CBWR"] == "AVX2"
