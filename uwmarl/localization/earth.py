"""The earth parameters a survey may not know: one record each, read by every stage that names one.

An *earth model* is the tuple ``(depth_m, conductivity_s_per_m, source_depth_m)`` that
:meth:`uwmarl.localization.dataset.DatasetSpec.earth_models` draws and a field table is built
from. Each :class:`EarthParam` says how its value sits in such a model, which ``data.*`` range
randomises it, which ``localizer.refine_*`` keys estimate it in the refinement, the step of its
central difference in the Cramér-Rao bound, and the name of its error metric; the data
validation, the refinement's search axes, the bound with unknown earth parameters, the true values
of test samples and the metric names all come from :data:`EARTH_PARAMS`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

#: ``(depth_m, conductivity_s_per_m, source_depth_m)``: layer tops (m), layer conductivities
#: (S/m; index 1 the water, 2 the seabed) and the source depth (m)
EarthModel = tuple[tuple[float, ...], tuple[float, ...], float]


@dataclass(frozen=True)
class EarthParam:
    """One earth parameter, in the units the refinement and the bound work in."""

    name: str
    """Field-table parameter (refinement axis, bound unknown): ``log_seabed_s_per_m``, ..."""
    refine: str
    """``localizer.refine_<refine>_nodes`` estimates it over ``localizer.<range_key>``."""
    range_key: str
    """The ``localizer`` key of its prior range (in ``unit``, linear even when ``log``)."""
    unit: str
    log: bool
    """The parameter is the log of the physical value (nodes log-spaced over the range)."""
    data_range: str
    """The ``data`` key whose range randomises it (``None`` there: known, at its nominal)."""
    step: float
    """Central-difference step of the bound, in the parameter's own units."""
    metric: str
    """``refined_dipole/<metric>``: the median absolute error of its estimate."""
    get: Callable[[EarthModel], float]
    """Its value in an earth model."""
    put: Callable[[EarthModel, float], EarthModel]
    """The model with its value replaced."""


def _with(seq: tuple[float, ...], i: int, v: float) -> tuple[float, ...]:
    return tuple(v if j == i else x for j, x in enumerate(seq))


#: the estimable earth parameters, by field-table name, in the refinement's axis order
EARTH_PARAMS: dict[str, EarthParam] = {p.name: p for p in (
    EarthParam("log_seabed_s_per_m", "seabed", "refine_seabed_range_s_per_m", "S/m", True,
               "seabed_conductivity_range_s_per_m", 0.01, "seabed_log_err_median",
               get=lambda m: math.log(m[1][2]),
               put=lambda m, v: (m[0], _with(m[1], 2, math.exp(v)), m[2])),
    EarthParam("water_depth_m", "water_depth", "refine_water_depth_range_m", "m", False,
               "water_depth_range_m", 0.05, "water_depth_err_m_median",
               get=lambda m: m[0][1],
               put=lambda m, v: (_with(m[0], 1, v), m[1], m[2])),
    EarthParam("source_depth_m", "source_depth", "refine_source_depth_range_m", "m", False,
               "source_depth_range_m", 0.05, "source_depth_err_m_median",
               get=lambda m: m[2],
               put=lambda m, v: (m[0], m[1], float(v))),
)}  # fmt: skip


def with_earth(model: EarthModel, values: dict[str, float]) -> EarthModel:
    """``model`` with the parameters in ``values`` (keys of :data:`EARTH_PARAMS`) replaced."""
    for name, v in values.items():
        model = EARTH_PARAMS[name].put(model, v)
    return model
