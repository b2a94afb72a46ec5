"""The status of a filter run: the one table of codes, written by the filter kernel
(estimation/batch_filter.py) into ``status`` arrays and read by the campaign, the results file
and the reports."""

from __future__ import annotations

import enum


class RunStatus(enum.IntEnum):
    """How a filter run ended (``status`` array values, int8).

    ``OK``: every epoch processed. ``INTEGRATION_FAILED``: the propagated estimate was not
    finite. ``DIVERGED``: a residual beyond the divergence threshold, an innovation variance
    not positive, or a covariance lost (a variance not positive, an entry not finite). A
    failed run's outputs are NaN from its failing epoch on.
    """

    OK = 0
    INTEGRATION_FAILED = 1
    DIVERGED = 2

    @property
    def label(self) -> str:
        """The name the results file stores: ``ok``, ``integration_failed``, ``diverged``."""
        return self.name.lower()


#: code -> label of every status (the results file's ``status_codes`` / ``status_names``).
STATUS_NAMES = {status: status.label for status in RunStatus}

#: The codes as plain ints, as the numba kernels write and compare them
#: (estimation/batch_filter.py, estimation/group_update.py).
STATUS_OK = int(RunStatus.OK)
STATUS_INTEGRATION_FAILED = int(RunStatus.INTEGRATION_FAILED)
STATUS_DIVERGED = int(RunStatus.DIVERGED)
