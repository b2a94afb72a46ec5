"""The ephemeris Moon at a campaign's epochs, for drawing its states in the Earth-Moon frame.

An ephemeris campaign's states are geocentric inertial (GCRF for the JPL DE files); its
figures also show them in the instantaneous Earth-Moon rotating frame of the same ephemeris'
Moon (``frames.geocentric_to_synodic``, the mapping of the OEM export and of the quasi-halo's
first guess, docs/design/frames.md). The report (report/) draws from a results file and may
not import dynamics/; this module hands it ``dynamics.ephemeris.moon_states_m``, the one
implementation (the OEM export's mapping uses it too): plain arrays, SI, seconds past the
epoch (TDB).
"""

from __future__ import annotations

from liaison_cli.dynamics.ephemeris import moon_states_m

__all__ = ["moon_states_m"]
