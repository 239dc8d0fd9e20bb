"""Unit constants: niasa works in SI units (m, s, N, A, N/m); multiply to convert *into* SI.

>>> from niasa.units import nm, um, N_per_um
>>> 3 * nm
3e-09
>>> 8.66 * N_per_um
8660000.0
"""

from __future__ import annotations

__all__ = ["N_per_um", "kHz", "mm", "ms", "nm", "pm", "um", "us"]

pm: float = 1e-12
"""One picometre [m]."""
nm: float = 1e-9
"""One nanometre [m]."""
um: float = 1e-6
"""One micrometre [m]."""
mm: float = 1e-3
"""One millimetre [m]."""
ms: float = 1e-3
"""One millisecond [s]."""
us: float = 1e-6
"""One microsecond [s]."""
kHz: float = 1e3
"""One kilohertz [Hz]."""
N_per_um: float = 1e6
"""One newton per micrometre [N/m] (the paper's unit of contact stiffness)."""
