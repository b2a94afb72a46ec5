"""Results: the HDF5 file a campaign writes and the reader that gives the campaign back.

Owns the file layout (``layout.py``: dataset -> axes, units, frame) and the only h5py code
(``hdf5.py``: versioned write and read, the ``observability/`` group; ``sweep_file.py``: sweep
files; ``reading.py``: one-line errors for every unreadable file; ``atomic.py``: locked
temporaries and renames; ``paths.py``: output paths checked before the work);
docs/design/results-file.md describes the format.
"""

from liaison_cli.results.hdf5 import (
    CampaignOverview,
    StoredCampaign,
    StoredObservability,
    check_observability_output,
    has_observability,
    read_campaign,
    read_observability,
    read_overview,
    read_summary,
    write_campaign,
    write_observability,
)
from liaison_cli.results.paths import check_output_directory, check_output_file
from liaison_cli.results.sweep_file import check_sweep_output

__all__ = [
    "CampaignOverview",
    "StoredCampaign",
    "StoredObservability",
    "check_observability_output",
    "check_output_directory",
    "check_output_file",
    "check_sweep_output",
    "has_observability",
    "read_campaign",
    "read_observability",
    "read_overview",
    "read_summary",
    "write_campaign",
    "write_observability",
]
