"""Plots of sabat output files (flight, ensemble, launch window).

Each plotting function takes an opened, checked file (see ``reader``) and
returns a ``Plot``: the matplotlib figure and a dictionary of the arrays it
drew, so that tests can compare what is on the picture with the HDF5 data.
"""
