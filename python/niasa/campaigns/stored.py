"""Result tables on disk: a Parquet file whose schema metadata holds the result's settings and a
SHA-256 digest of the content, written atomically and checked when read.

One mechanism for every result kind (:class:`~niasa.CampaignResult`, :class:`~niasa.SweepResult`,
the shoot-out's per-plant tables): a kind is a metadata key (``b"niasa.campaign"``, ...) and a
name for messages ("campaign result").
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from niasa._files import atomic_path
from niasa.errors import ParameterError, ResultFileError

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["check_suffix", "content_digest", "holds", "read", "write"]

T = TypeVar("T")

SUFFIXES = (".parquet", ".pq")


def content_digest(frame: pd.DataFrame, meta: dict[str, Any]) -> str:
    """SHA-256 over the table's columns (names, kinds and values, bit for bit) and ``meta``."""
    import hashlib

    h = hashlib.sha256(json.dumps(meta, sort_keys=True, allow_nan=True).encode())
    for name in frame.columns:
        values = frame[name].to_numpy()
        h.update(json.dumps(str(name)).encode())
        if values.dtype.kind in "biuf":
            h.update(f"{values.dtype.kind}{values.dtype.itemsize}".encode())
            h.update(np.ascontiguousarray(values).tobytes())
        else:
            h.update(json.dumps([str(v) for v in values]).encode())
    return h.hexdigest()


def check_suffix(path: str | os.PathLike[str]) -> None:
    """:class:`ParameterError` unless ``path`` ends in ``.parquet`` or ``.pq`` (any case)."""
    name = os.fspath(path)
    if not name.lower().endswith(SUFFIXES):
        raise ParameterError(
            f"invalid path = {name!r}: this writes Parquet ({', '.join(SUFFIXES)}); for "
            "another format write the result's table with pandas (e.g. its .to_csv(...))",
            "path",
        )


def pyarrow() -> tuple[Any, Any]:
    """``(pyarrow, pyarrow.parquet)``, or the extra's install hint."""
    from niasa._extras import require

    what = "saving and loading results"
    return require("pyarrow", "parquet", what), require("pyarrow.parquet", "parquet", what)


def write(
    path: str | os.PathLike[str], frame: pd.DataFrame, key: bytes, meta: dict[str, Any]
) -> None:
    """Write ``frame`` to the Parquet file ``path`` with ``meta`` and its digest under ``key``,
    atomically (a failed write leaves the previous file)."""
    check_suffix(path)
    pa, pq = pyarrow()
    table = pa.Table.from_pandas(frame, preserve_index=False)
    stored = {**meta, "sha256": content_digest(frame, meta)}
    schema_meta = dict(table.schema.metadata or {})
    schema_meta[key] = json.dumps(stored).encode()
    with atomic_path(path) as tmp:
        pq.write_table(table.replace_schema_metadata(schema_meta), os.fspath(tmp))


def read(name: str, key: bytes, what: str, build: Callable[[pd.DataFrame, dict[str, Any]], T]) -> T:
    """``build(table, metadata)`` of the file ``name`` written by :func:`write` under ``key``.

    Raises :class:`~niasa.errors.ResultFileError` naming ``what`` (e.g. "niasa sweep result")
    when the file is not one, cannot be read or built (a missing key, a damaged column), or its
    content does not match its digest."""
    _, pq = pyarrow()
    try:
        table = pq.read_table(name)
        raw = (table.schema.metadata or {}).get(key)
        if raw is None:
            raise ResultFileError(f"{name} is not a {what}", name)
        meta = json.loads(raw)
        digest = meta.pop("sha256")
        frame = table.to_pandas()
        result = build(frame, meta)
    except ResultFileError:
        raise
    except Exception as e:  # pyarrow, JSON, missing keys: anything a damaged file causes
        raise ResultFileError(
            f"{name} is not a readable {what} ({type(e).__name__}: {e})", name
        ) from None
    if digest != content_digest(frame, meta):
        raise ResultFileError(
            f"{name} is corrupt: its content does not match the digest saved with it", name
        )
    return result


def holds(path: str, key: bytes) -> bool:
    """Whether ``path`` is a Parquet file with metadata under ``key``."""
    _, pq = pyarrow()
    try:
        return key in (pq.read_schema(path).metadata or {})
    except Exception:
        return False
