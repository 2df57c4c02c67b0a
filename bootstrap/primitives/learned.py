"""A learned periodic DMP: its parameters, anchors and the weights of eq. (19), as a JSON-able record."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bootstrap.primitives.parameters import DMPParameters

FORMAT_TAG = "learn-to-wipe periodic DMP v1"


@dataclass(frozen=True, eq=False)
class LearnedDMP:
    """A learned periodic DMP: parameters, per-dimension anchors and weights of eq. (19).

    Arrays are stored read-only.  `to_dict` / `from_dict` convert to and from plain
    JSON-able dicts (floats survive a JSON round trip exactly).

    Attributes
    ----------
    parameters : DMPParameters
    anchors_m : ndarray, shape (D,)
        Attractor g per dimension (m), eq. (18).
    start_position_m : ndarray, shape (D,)
        Position at the start of the learned trajectory (m); default `DMPIntegrator.reset` state.
    transient_weights : ndarray, shape (D, M)
        w~ of eq. (19).
    periodic_weights : ndarray, shape (D, N)
        w of eq. (19).
    dimension_names : tuple of str, length D
        E.g. ("x", "y") or ("x", "y", "z").
    """

    parameters: DMPParameters
    anchors_m: NDArray[np.float64]
    start_position_m: NDArray[np.float64]
    transient_weights: NDArray[np.float64]
    periodic_weights: NDArray[np.float64]
    dimension_names: tuple[str, ...]

    def __post_init__(self) -> None:
        p = self.parameters
        names = tuple(str(n) for n in self.dimension_names)
        d = len(names)
        if d == 0 or len(set(names)) != d:
            raise ValueError(f"LearnedDMP.dimension_names = {names!r}: must be non-empty and distinct")
        expected = {
            "anchors_m": (d,),
            "start_position_m": (d,),
            "transient_weights": (d, p.n_transient),
            "periodic_weights": (d, p.n_periodic),
        }
        for name, shape in expected.items():
            array = np.array(getattr(self, name), dtype=float, order="C")
            if array.shape != shape:
                raise ValueError(f"LearnedDMP.{name} has shape {array.shape}: must be {shape} for {d} dimensions")
            if not np.all(np.isfinite(array)):
                raise ValueError(f"LearnedDMP.{name}: contains non-finite values")
            array.flags.writeable = False
            object.__setattr__(self, name, array)
        object.__setattr__(self, "dimension_names", names)

    @property
    def n_dims(self) -> int:
        """D, the number of transformation systems."""
        return len(self.dimension_names)

    def translated(self, offset_m: ArrayLike) -> LearnedDMP:
        """The same DMP moved by ``offset_m`` (shape (D,), m): anchors and start shift, weights unchanged."""
        offset = np.asarray(offset_m, dtype=float)
        return replace(self, anchors_m=self.anchors_m + offset, start_position_m=self.start_position_m + offset)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able dict (str, float, int, lists) of this DMP."""
        return {
            "format": FORMAT_TAG,
            "parameters": asdict(self.parameters),
            "dimension_names": list(self.dimension_names),
            "anchors_m": self.anchors_m.tolist(),
            "start_position_m": self.start_position_m.tolist(),
            "transient_weights": self.transient_weights.tolist(),
            "periodic_weights": self.periodic_weights.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> LearnedDMP:
        """Inverse of `to_dict`; raises ValueError (TypeError for a non-dict) naming what is missing or malformed."""
        if not isinstance(data, dict):
            raise TypeError(f"LearnedDMP.from_dict: expected a dict, got {type(data).__name__}")
        if data.get("format") != FORMAT_TAG:
            raise ValueError(f"LearnedDMP.from_dict: format = {data.get('format')!r}: must be {FORMAT_TAG!r}")
        keys = ("parameters", "dimension_names", "anchors_m", "start_position_m", "transient_weights",
                "periodic_weights")
        missing = [k for k in keys if k not in data]
        if missing:
            raise ValueError(f"LearnedDMP.from_dict: missing keys {missing}; expected {list(keys)}")
        raw = data["parameters"]
        known = {f.name for f in fields(DMPParameters)}
        if not isinstance(raw, dict) or set(raw) - known:
            unknown = sorted(set(raw) - known) if isinstance(raw, dict) else raw
            raise ValueError(f"LearnedDMP.from_dict: parameters has unknown entries {unknown}; valid: {sorted(known)}")
        return cls(
            parameters=DMPParameters(**raw),
            anchors_m=np.asarray(data["anchors_m"], dtype=float),
            start_position_m=np.asarray(data["start_position_m"], dtype=float),
            transient_weights=np.asarray(data["transient_weights"], dtype=float).reshape(
                len(data["dimension_names"]), -1
            ),
            periodic_weights=np.asarray(data["periodic_weights"], dtype=float).reshape(
                len(data["dimension_names"]), -1
            ),
            dimension_names=tuple(data["dimension_names"]),
        )
