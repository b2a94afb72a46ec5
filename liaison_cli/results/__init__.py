"""Results: the HDF5 file a campaign writes and the reader that gives the campaign back.

Owns the file layout (``layout.py``: dataset -> axes, units, frame, dimensions) and the only
h5py code: ``campaign_file.py`` (versioned write and read of a campaign), ``summary_file.py``
(its ``summary/`` group), ``observability_file.py`` (the ``observability/`` group),
``sweep_file.py`` (sweep files), ``io.py`` (datasets, storage, atomic write, format check),
``dimensions.py`` (HDF5 dimension scales), ``reading.py`` (one-line errors for every
unreadable file), ``atomic.py`` (locked temporaries and renames), ``paths.py`` (output paths
checked before the work); docs/design/results-file.md describes the format.
"""

from liaison_cli.results.campaign_file import (
    CampaignOverview,
    StoredCampaign,
    read_campaign,
    read_overview,
    read_summary,
    write_campaign,
)
from liaison_cli.results.layout import StateReference
from liaison_cli.results.observability_file import (
    StoredObservability,
    check_observability_output,
    has_observability,
    read_observability,
    write_observability,
)
from liaison_cli.results.paths import check_output_directory, check_output_file
from liaison_cli.results.sweep_file import check_sweep_output

__all__ = [
    "CampaignOverview",
    "StateReference",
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
