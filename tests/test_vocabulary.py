"""Result objects share one export vocabulary: ``to_pandas()`` (the data), ``summary()`` (a
DataFrame), ``plot()`` (a matplotlib Figure) and ``str()`` (text)."""

from __future__ import annotations

import niasa
import numpy as np
import pandas as pd
import pytest

STAGE = niasa.Stage.als130h(noise=False)
PID = niasa.tunings.factory(STAGE)


def _results() -> dict[str, object]:
    move = niasa.profiles.point_to_point(1e-4, 1.0)
    trace = niasa.simulate(STAGE, PID, move, 0.1)
    camp = niasa.campaign(
        STAGE,
        {"PID": PID},
        move,
        niasa.StepPattern(1, 1, 1),
        record=0.05,
        in_position_window=0.02,
        progress=False,
    )
    shoot = niasa.shootout(
        STAGE,
        {"PID": PID},
        move,
        {"Dahl": STAGE.friction},
        niasa.StepPattern(1, 1, 1),
        record=0.05,
        in_position_window=0.02,
        progress=False,
    )
    loop = niasa.linear_loop(STAGE, PID, np.geomspace(10.0, 3000.0, 50))
    t = np.arange(4000) / 8000.0
    x = 1e-7 * np.sin(2 * np.pi * 16 * t)
    fit = niasa.identify.fit_dahl(x, 0.5 * np.tanh(x / 5e-8))
    return {"trace": trace, "campaign": camp, "shootout": shoot, "loop": loop, "fit": fit}


RESULTS = _results()


@pytest.mark.parametrize("name", sorted(RESULTS))
def test_every_result_speaks_the_vocabulary(name: str) -> None:
    """Fails if a result lacks ``to_pandas``/``summary`` returning DataFrames or gives no text
    for ``str``."""
    res = RESULTS[name]
    assert isinstance(res.to_pandas(), pd.DataFrame)  # type: ignore[attr-defined]
    summary = res.summary()  # type: ignore[attr-defined]
    assert isinstance(summary, pd.DataFrame) and len(summary) > 0
    assert isinstance(str(res), str) and str(res)
    assert callable(getattr(res, "plot", None))


def test_old_names_still_work() -> None:
    """Fails if an alias drifts from the name it stands for."""
    camp, shoot = RESULTS["campaign"], RESULTS["shootout"]
    pd.testing.assert_frame_equal(camp.to_pandas(), camp.tidy())  # type: ignore[attr-defined]
    pd.testing.assert_frame_equal(shoot.summary(), shoot.table())  # type: ignore[attr-defined]
    trace = RESULTS["trace"]
    assert trace.summary().iloc[0]["peak_error"] == trace.info()["peak_error"]  # type: ignore[attr-defined]
