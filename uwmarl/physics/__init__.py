"""Pure, batched physics of the shaft-rate electric field (paper Sec II-D, eqs 14-17).

* :func:`hed_field` — field of a horizontal electric dipole in a layered sea (eq 14).
* :class:`FieldTable` — its fast path: many sources at one depth, fixed receivers.
* :func:`add_noise`, :func:`data_weights`, :func:`misfit` — eqs 16, 17 and 15.
"""

from uwmarl.physics.field import FieldTable, hed_field, layer_model
from uwmarl.physics.layered import LayerModel
from uwmarl.physics.noise import add_noise, data_vector, data_weights, misfit

__all__ = [
    "FieldTable",
    "LayerModel",
    "add_noise",
    "data_vector",
    "data_weights",
    "hed_field",
    "layer_model",
    "misfit",
]
