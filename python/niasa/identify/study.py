"""Many identifications with known truth: the paper's Tables 1 and 2, plus recovery errors."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["StudyResult"]


def _stats(v: NDArray[np.float64]) -> dict[str, float]:
    v = v[np.isfinite(v)]
    if v.size == 0:
        return dict.fromkeys(("mean", "std", "min", "max"), float("nan"))
    return {
        "mean": float(v.mean()),
        "std": float(v.std(ddof=1)) if v.size > 1 else 0.0,
        "min": float(v.min()),
        "max": float(v.max()),
    }


@dataclass(frozen=True, eq=False, repr=False)
class StudyResult:
    """Per-run truth and estimates of an identification study (SI units).

    Attributes
    ----------
    kind : str
        ``"profile"`` (Table 1) or ``"settling"`` (Table 2).
    group : ndarray
        Group of each run: the profile frequency [Hz], or the step distance [m].
    true_sigma, true_fc : ndarray
        Friction simulated in each run [N/m], [N].
    sigma, fc : ndarray
        Identified parameters [N/m], [N] (NaN where a run failed).
    rms : ndarray
        Residual rms of each fit [N].
    """

    kind: str
    group: NDArray[np.float64]
    true_sigma: NDArray[np.float64]
    true_fc: NDArray[np.float64]
    sigma: NDArray[np.float64]
    fc: NDArray[np.float64]
    rms: NDArray[np.float64]

    def __len__(self) -> int:
        return len(self.group)

    @property
    def sigma_error(self) -> NDArray[np.float64]:
        """Relative recovery error of sigma, ``sigma / true_sigma − 1`` [-]."""
        return self.sigma / self.true_sigma - 1.0

    @property
    def fc_error(self) -> NDArray[np.float64]:
        """Relative recovery error of fc, ``fc / true_fc − 1`` [-]."""
        return self.fc / self.true_fc - 1.0

    def summary(self) -> dict[float, dict[str, dict[str, float]]]:
        """Per group: mean, std, min, max of ``sigma`` [N/m] and ``fc`` [N] (the paper's table),
        of the truth (``true_sigma``, ``true_fc``), and of the relative errors
        (``sigma_error``, ``fc_error``, with ``median_abs``)."""
        out: dict[float, dict[str, dict[str, float]]] = {}
        for g in np.unique(self.group):
            m = self.group == g
            d = {
                k: _stats(getattr(self, k)[m])
                for k in ("sigma", "fc", "true_sigma", "true_fc", "sigma_error", "fc_error")
            }
            for k in ("sigma_error", "fc_error"):
                v = getattr(self, k)[m]
                d[k]["median_abs"] = float(np.nanmedian(np.abs(v)))
            out[float(g)] = d
        return out

    def table(self) -> str:
        """The summary as a text table in the paper's units (N/µm, N), with recovery errors."""
        s = self.summary()
        label = "{:g} Hz" if self.kind == "profile" else "{:g} mm step"
        heads = [label.format(g if self.kind == "profile" else g * 1e3) for g in s]
        lines = ["".ljust(22) + "".join(h.center(20) for h in heads)]
        lines.append("".ljust(22) + "".join("σ [N/µm]".rjust(10) + "Fc [N]".rjust(10) for _ in s))
        rows = [
            ("Mean", "mean", 1.0),
            ("St. Dev.", "std", 1.0),
            ("Min.", "min", 1.0),
            ("Max.", "max", 1.0),
        ]
        for name, key, _ in rows:
            cells = "".join(
                f"{d['sigma'][key] / 1e6:10.2f}{d['fc'][key]:10.2f}" for d in s.values()
            )
            lines.append(name.ljust(22) + cells)
        lines.append(
            "truth, mean".ljust(22)
            + "".join(
                f"{d['true_sigma']['mean'] / 1e6:10.2f}{d['true_fc']['mean']:10.2f}"
                for d in s.values()
            )
        )
        for name, key in (
            ("error, mean [%]", "mean"),
            ("error, median |.| [%]", "median_abs"),
            ("error, std [%]", "std"),
        ):
            lines.append(
                name.ljust(22)
                + "".join(
                    f"{100 * d['sigma_error'][key]:10.2f}{100 * d['fc_error'][key]:10.2f}"
                    for d in s.values()
                )
            )
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"StudyResult(kind={self.kind!r}, {len(self)} runs)\n{self.table()}"

    def _repr_html_(self) -> str:
        import html

        return (
            f"<div><strong>StudyResult ({html.escape(self.kind)}, {len(self)} runs)</strong>"
            f"<pre>{html.escape(self.table())}</pre></div>"
        )

    def to_pandas(self) -> pd.DataFrame:
        """One row per run (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(
            {
                "group": self.group,
                "true_sigma [N/m]": self.true_sigma,
                "true_fc [N]": self.true_fc,
                "sigma [N/m]": self.sigma,
                "fc [N]": self.fc,
                "rms [N]": self.rms,
                "sigma_error [-]": self.sigma_error,
                "fc_error [-]": self.fc_error,
            }
        )

    @classmethod
    def _from_runs(
        cls, kind: str, group: ArrayLike, truth: Any, fits: Sequence[Any]
    ) -> StudyResult:
        def arr(values: Any) -> NDArray[np.float64]:
            return np.asarray(values, dtype=np.float64)

        return cls(
            kind=kind,
            group=arr(group),
            true_sigma=arr(truth[0]),
            true_fc=arr(truth[1]),
            sigma=arr([f.sigma if f is not None else np.nan for f in fits]),
            fc=arr([f.fc if f is not None else np.nan for f in fits]),
            rms=arr([f.rms if f is not None else np.nan for f in fits]),
        )
