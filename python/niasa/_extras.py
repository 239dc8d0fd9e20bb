"""The optional dependencies, imported on first use, each with its install hint.

=========  ====================  ==========================================================
extra      module                what needs it
=========  ====================  ==========================================================
plot       ``matplotlib``        every ``.plot()``, the report's figures, the CLI's figures
control    ``control``           ``LoopTransmission.to_control``, ``Pid.to_control``
parquet    ``pyarrow``           ``CampaignResult.save/load``, the CLI's ``.parquet`` tables
dask       ``distributed``       a ``dask.distributed.Client`` as a campaign's ``executor``
=========  ====================  ==========================================================
"""

from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["EXTRAS", "require"]

EXTRAS: dict[str, str] = {
    "matplotlib": "plot",
    "matplotlib.pyplot": "plot",
    "control": "control",
    "pyarrow": "parquet",
    "pyarrow.parquet": "parquet",
    "distributed": "dask",
    "dask": "dask",
}
"""Module → the extra that installs it."""


def require(module: str, extra: str | None = None, what: str | None = None) -> ModuleType:
    """``module`` imported, or an ImportError naming ``pip install 'niasa[extra]'``."""
    extra = extra or EXTRAS[module]
    try:
        return importlib.import_module(module)
    except ImportError as e:
        top = module.split(".")[0]
        raise ImportError(
            f"{what or 'this'} needs {top}: pip install 'niasa[{extra}]'", name=top
        ) from e
