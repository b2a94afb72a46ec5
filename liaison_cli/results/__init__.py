"""Results: the HDF5 file a campaign writes and the reader that gives the campaign back.

Owns the file layout (``layout.py``: dataset -> axes, units, frame) and the only h5py code
(``hdf5.py``: atomic write, versioned read, the ``observability/`` group);
docs/design/results-file.md describes the format.
"""

from liaison_cli.results.hdf5 import (
    CampaignOverview,
    StoredCampaign,
    StoredObservability,
    read_campaign,
    read_observability,
    read_overview,
    read_summary,
    write_campaign,
    write_observability,
)

__all__ = [
    "CampaignOverview",
    "StoredCampaign",
    "StoredObservability",
    "read_campaign",
    "read_observability",
    "read_overview",
    "read_summary",
    "write_campaign",
    "write_observability",
]
