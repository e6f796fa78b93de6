"""Viscoelastic materials: the standard models, material functions, conversions and fits.

* :mod:`~ve_circuits.materials.library` -- the shipped model library ``ve:models.lib``;
* :mod:`~ve_circuits.materials.functions` -- operator, G(t), J(t), E*(w), spectra of a network;
* :mod:`~ve_circuits.materials.convert` -- exact parameter maps between equivalent networks;
* :mod:`~ve_circuits.materials.data` -- material data files with units;
* :mod:`~ve_circuits.materials.fit` -- fits to creep, relaxation and DMA data;
* :mod:`~ve_circuits.materials.plots` -- J(t), G(t) and E', E'', tan delta plots.
"""
