"""Measurements: crosslink observables, their partials, and the noise and bias models behind them.

Owns the one measurement model (kernels.py: numba range, range-rate and light-time range with
partials; observables.py: the `Observable` enum, `ObservableSpec` and `predict`;
docs/design/measurements.md), the link budget (C/N0 from EIRP, path loss, G/T), the
radiometric error models (PN and time-derived ranging, Doppler range-rate) that turn it into
measurement sigmas, the live `Crosslink` (link_model.py), the simulated measurements
(simulate.py) and the link geometry: distance range, occultation gaps (visibility.py).
crosslink.py is the numpy oracle of kernels.py, for the tests only.
"""
