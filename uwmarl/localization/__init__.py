"""Stage 1: locate the target from its shaft-rate field on seafloor sensors.

* :mod:`~uwmarl.localization.layout` -- sensor positions and the label grid of a site,
* :mod:`~uwmarl.localization.dataset` -- cached, seeded datasets from the forward model (eq 16),
* :mod:`~uwmarl.localization.features` -- network inputs built from the noisy field,
* :mod:`~uwmarl.localization.models` -- the registry: ``cnn`` (eqs 26-30), ``elman``, ``bp``,
* :mod:`~uwmarl.localization.train` / :mod:`~uwmarl.localization.evaluate` -- one loop, metrics,
* :mod:`~uwmarl.localization.inversion` -- gradient inversion (eqs 15, 17) and the CRLB,
* :mod:`~uwmarl.localization.figures` -- the paper's accuracy / loss curves (Figs 3-5).
"""
