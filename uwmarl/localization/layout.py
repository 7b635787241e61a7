"""Site geometry: where the seafloor sensors are and how the site is cut into label cells.

Coordinates are metres, x east, y north, z positive down (the forward model's convention). Sensors
lie on the seafloor along ``n_lines`` lines parallel to the x-axis, spaced evenly along each line
at the centres of ``sensors_per_line`` equal segments of the site's x-extent (so a one-line layout
of 40 sensors on the 4 km site has a 100 m pitch, from -1950 m to 1950 m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from uwmarl.utils.errors import ConfigError


def check_site(site_m: list[float] | tuple[float, ...]) -> tuple[float, float, float, float]:
    """Validate ``data.site_m`` = [x_min, x_max, y_min, y_max] (m) and return it as a tuple."""
    if len(site_m) != 4:
        raise ConfigError(f"data.site_m must be [x_min, x_max, y_min, y_max], got {list(site_m)}")
    x0, x1, y0, y1 = (float(v) for v in site_m)
    if not (x1 > x0 and y1 > y0):
        raise ConfigError(f"data.site_m must have x_max > x_min and y_max > y_min, got {site_m}")
    return x0, x1, y0, y1


def line_positions_y(
    site_m: tuple[float, float, float, float], n_lines: int, line_y_m: list[float] | None
) -> list[float]:
    """y (m) of each sensor line: given, or the centres of ``n_lines`` equal strips of the site."""
    x0, x1, y0, y1 = site_m
    if n_lines < 1:
        raise ConfigError(f"data.n_lines must be >= 1, got {n_lines}")
    if line_y_m is None:
        return [y0 + (j + 0.5) * (y1 - y0) / n_lines for j in range(n_lines)]
    if len(line_y_m) != n_lines:
        raise ConfigError(f"data.line_y_m has {len(line_y_m)} entries, data.n_lines is {n_lines}")
    for y in line_y_m:
        if not y0 <= y <= y1:
            raise ConfigError(f"data.line_y_m value {y} lies outside the site [{y0}, {y1}]")
    return [float(y) for y in line_y_m]


def sensor_positions(
    *,
    site_m: list[float] | tuple[float, ...],
    n_lines: int,
    sensors_per_line: int,
    line_y_m: list[float] | None,
    seafloor_m: float,
) -> torch.Tensor:
    """Seafloor sensor positions, float64 ``(n_lines * sensors_per_line, 3)`` [x, y, z] in m.

    Ordered line by line (row-major), so ``.view(n_lines, sensors_per_line, 3)`` is the array
    image the CNN sees.
    """
    site = check_site(site_m)
    if sensors_per_line < 1:
        raise ConfigError(f"data.sensors_per_line must be >= 1, got {sensors_per_line}")
    x0, x1 = site[0], site[1]
    xs = torch.tensor(
        [x0 + (i + 0.5) * (x1 - x0) / sensors_per_line for i in range(sensors_per_line)],
        dtype=torch.float64,
    )
    ys = torch.tensor(line_positions_y(site, n_lines, line_y_m), dtype=torch.float64)
    gy, gx = torch.meshgrid(ys, xs, indexing="ij")
    gz = torch.full_like(gx, float(seafloor_m))
    return torch.stack([gx, gy, gz], dim=-1).reshape(-1, 3)


@dataclass(frozen=True)
class LabelGrid:
    """Square cells of side ``cell_m`` tiling the site; class = ``iy * nx + ix``."""

    x0: float
    y0: float
    cell_m: float
    nx: int
    ny: int

    @classmethod
    def build(cls, site_m: list[float] | tuple[float, ...], cell_m: float) -> LabelGrid:
        """Raise ConfigError unless ``cell_m`` > 0 divides both site extents (to 1e-6 relative)."""
        x0, x1, y0, y1 = check_site(site_m)
        if not cell_m > 0:
            raise ConfigError(f"data.cell_m must be > 0, got {cell_m}")
        n = []
        for extent, axis in ((x1 - x0, "x"), (y1 - y0, "y")):
            k = extent / cell_m
            if abs(k - round(k)) > 1e-6 * max(1.0, k) or round(k) < 1:
                raise ConfigError(
                    f"data.cell_m={cell_m} does not tile the site's {axis}-extent {extent} m"
                )
            n.append(round(k))
        return cls(x0=x0, y0=y0, cell_m=float(cell_m), nx=n[0], ny=n[1])

    @property
    def n_classes(self) -> int:
        return self.nx * self.ny

    def index(self, xy: torch.Tensor) -> torch.Tensor:
        """Cell index (int64 ``(...,)``) of positions ``xy`` (``(..., 2)`` m); edges clamp in."""
        ix = torch.floor((xy[..., 0] - self.x0) / self.cell_m).long().clamp_(0, self.nx - 1)
        iy = torch.floor((xy[..., 1] - self.y0) / self.cell_m).long().clamp_(0, self.ny - 1)
        return iy * self.nx + ix

    def centres(self, dtype: torch.dtype = torch.float64) -> torch.Tensor:
        """Cell centres ``(n_classes, 2)`` in m, in class order."""
        cx = self.x0 + (torch.arange(self.nx, dtype=dtype) + 0.5) * self.cell_m
        cy = self.y0 + (torch.arange(self.ny, dtype=dtype) + 0.5) * self.cell_m
        gy, gx = torch.meshgrid(cy, cx, indexing="ij")
        return torch.stack([gx, gy], dim=-1).reshape(-1, 2)

    def as_dict(self) -> dict[str, float | int]:
        return {"x0": self.x0, "y0": self.y0, "cell_m": self.cell_m, "nx": self.nx, "ny": self.ny}


def half_diagonal(cell_m: float) -> float:
    """Largest distance (m) from a cell's centre to a point inside it."""
    return cell_m * math.sqrt(0.5)
