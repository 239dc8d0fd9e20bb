"""The checks every public entry point shares: stage, controller, seed, frequency grid.

Each raises :class:`~niasa.errors.ParameterError` naming the argument; each exists here once.
"""

from __future__ import annotations

import operator
from collections.abc import Mapping
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from niasa._args import frequency_fault
from niasa._parallel import numpy_seed
from niasa.control import CONTROLLERS, Controller
from niasa.errors import ParameterError
from niasa.stage import Stage

__all__ = [
    "SEED_LIMIT",
    "controller",
    "frequencies",
    "model_against_stage",
    "names",
    "seed",
    "stage",
]

SEED_LIMIT: int = 2**64
"""Seeds are integers in ``[0, SEED_LIMIT)``: niasa-core takes them as 64-bit unsigned."""


def stage(value: Any, name: str = "stage") -> Stage:
    """``value`` if it is a :class:`~niasa.Stage`."""
    if not isinstance(value, Stage):
        raise ParameterError(f"invalid {name} = {value!r}: must be a niasa.Stage", name)
    return value


def controller(value: Any, name: str = "controller", parameter: str | None = None) -> Controller:
    """``value`` if it is a controller of the family (:data:`niasa.control.CONTROLLERS`); the
    error names ``name`` (and reports ``parameter``, default ``name``)."""
    if not isinstance(value, CONTROLLERS):
        kinds = ", ".join(f"niasa.{c.__name__}" for c in CONTROLLERS)
        shown = repr(value) if len(repr(value)) <= 60 else type(value).__name__
        raise ParameterError(
            f"invalid {name} = {shown}: must be a controller ({kinds})", parameter or name
        )
    return cast(Controller, value)


def model_against_stage(stage: Stage, controller: Controller, name: str = "controller") -> None:
    """A :class:`~niasa.errors.ModelWarning` when ``controller`` is NIASA with a model stiffer
    (``sigma_hat``) or stronger (``fc_hat``) than the stage's nominal friction."""
    import warnings

    from niasa._plausible import _user_level
    from niasa.control import Niasa
    from niasa.errors import ModelWarning

    friction = stage.friction
    if not isinstance(controller, Niasa) or friction is None:
        return
    from niasa._display import eng

    for field, value, truth, what in (
        ("sigma_hat", controller.sigma_hat, friction.presliding_stiffness, "pre-sliding stiffness"),
        ("fc_hat", controller.fc_hat, friction.sliding_force, "sliding force"),
    ):
        unit = "N/m" if field == "sigma_hat" else "N"
        if value > truth:
            warnings.warn(
                f"{name}.{field} = {eng(value, unit)} is above the stage's {what} "
                f"{eng(truth, unit)} ({type(friction).__name__}): NIASA's stability argument "
                "needs the model below the stage's; Niasa.for_stage(pid, stage) sets it from "
                "the stage",
                ModelWarning,
                stacklevel=_user_level(),
            )


def names(mapping: Mapping[Any, Any], parameter: str) -> list[str]:
    """The keys of ``mapping`` as the text that labels results (``str(key)``), refusing two
    keys with the same text (``1`` and ``"1"``): one of them would be lost."""
    out: dict[str, Any] = {}
    for key in mapping:
        if str(key) in out:
            raise ParameterError(
                f"invalid {parameter}: the names {out[str(key)]!r} and {key!r} collide (results "
                "are labelled by str(name)); give each its own name",
                parameter,
            )
        out[str(key)] = key
    return list(out)


def seed(value: Any, name: str = "seed") -> int:
    """``value`` as the ``int`` base seed in ``[0, 2**64)`` every random stream derives from.

    Accepted, and how each maps to the streams:

    * an ``int`` (or numpy integer) in ``[0, 2**64)``: the base seed itself;
    * a :class:`numpy.random.SeedSequence` ``s``: ``s.generate_state(1, numpy.uint64)[0]``
      (the sequence is not changed, so the same ``SeedSequence`` — or one built from the same
      entropy and spawn key — always gives the same streams);
    * a :class:`numpy.random.Generator` ``g``: one draw ``g.integers(2**64, dtype=uint64)``,
      which advances ``g``: successive calls with one generator give different streams, and
      the same sequence of calls from an equally seeded generator gives the same ones.

    The runs' own streams then derive from ``(base seed, run index)`` as always
    (:func:`niasa._parallel.derive_seed`), so results are identical for any worker count.
    """
    from_numpy = numpy_seed(value, SEED_LIMIT)
    if from_numpy is not None:
        return from_numpy
    try:
        value = operator.index(value)
    except TypeError:
        raise ParameterError(
            f"invalid {name} = {value!r}: must be an integer, a numpy SeedSequence or a "
            "numpy Generator",
            name,
        ) from None
    if not 0 <= value < SEED_LIMIT:
        raise ParameterError(f"invalid {name} = {value}: must be in [0, 2**64)", name)
    return int(value)


def frequencies(stage: Stage, freqs: ArrayLike) -> NDArray[np.float64]:
    """``freqs`` [Hz] as a 1-D float array obeying :func:`niasa._args.frequency_fault`'s rule
    (strictly increasing, in ``[1e-9 f_s, f_s / 2)``)."""
    try:
        f = np.atleast_1d(np.asarray(freqs, dtype=np.float64))
    except (TypeError, ValueError, OverflowError):
        f = np.empty((0, 0))
    fault = frequency_fault(f, stage.sample_rate)
    if fault is not None:
        raise ParameterError(f"invalid freqs: {fault}", "freqs")
    return f
