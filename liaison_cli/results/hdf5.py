"""Former home of the results-file code, split by issue 11 into ``io.py``,
``campaign_file.py``, ``summary_file.py`` and ``observability_file.py``: these names stay
importable from here for code written before the split. New code imports the modules."""

from liaison_cli.results.campaign_file import (
    CampaignOverview,
    StoredCampaign,
    read_campaign,
    read_overview,
    read_summary,
    write_campaign,
)
from liaison_cli.results.observability_file import (
    StoredObservability,
    check_observability_output,
    has_observability,
    read_observability,
    write_observability,
)

__all__ = [
    "CampaignOverview",
    "StoredCampaign",
    "StoredObservability",
    "check_observability_output",
    "has_observability",
    "read_campaign",
    "read_observability",
    "read_overview",
    "read_summary",
    "write_campaign",
    "write_observability",
]
