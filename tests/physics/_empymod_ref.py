"""empymod reference fields (the standard open-source 1-D modeller), in uwmarl's layout.

Key's 401-point filter is used: the default 201-point filter is off by up to 2e-4 for the small
cross-line component Ey at 1 m offset under 45 m of water (r / dz = 0.02), where the 401-point
filter, Anderson's 801-point filter and uwmarl's two independent evaluators agree to 1e-9.
"""

import numpy as np


def empymod_field(src, rec, *, freq, depth, conductivity, heading=0.0):
    """(3,) source, (R, 3) receivers -> (R, 3) complex (Ex, Ey, Ez) for a unit dipole."""
    import empymod

    res = [1.0 / c for c in conductivity]
    out = []
    for azimuth, dip in ((0.0, 0.0), (90.0, 0.0), (0.0, 90.0)):
        e = empymod.bipole(
            src=[src[0], src[1], src[2], np.rad2deg(heading), 0.0],
            rec=[rec[:, 0], rec[:, 1], rec[:, 2], azimuth, dip],
            depth=list(depth),
            res=res,
            freqtime=freq,
            verb=0,
            strength=0,
            htarg={"dlf": "key_401_2009"},
        )
        out.append(np.atleast_1d(np.asarray(e)))
    return np.stack(out, -1)
