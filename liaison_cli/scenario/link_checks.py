"""Checks of the links a campaign runs on (issue 11): the filter's grid of their cadences and
the agreement of each ``noise_from: reference`` link's SNRs with its budget. ``assemble_campaign``
adds these issues to the others, so that ``validate`` and ``run`` refuse the same files."""

from __future__ import annotations

from typing import TYPE_CHECKING

from liaison_cli.campaign.budget import MAX_EPOCHS, epoch_count
from liaison_cli.campaign.grid import CADENCE_RTOL, NoCommonStepError, common_step
from liaison_cli.campaign.setup import (
    CampaignSetup,
)
from liaison_cli.errors import Issue
from liaison_cli.measurements.link_model import NOISE_AGREEMENT_DB, noise_disagreements
from liaison_cli.scenario.model import Scenario

if TYPE_CHECKING:  # assemble imports this module
    from liaison_cli.scenario.assemble import Simulation


def _count(n: int) -> str:
    return f"{n:,}" if n < 10**15 else f"{float(n):.3g}"


def noise_issues(scenario: Scenario, simulation: Simulation) -> list[Issue]:
    """Return one issue per reference-distance SNR of a ``noise_from: reference`` link that
    its leg's budget misses by more than NOISE_AGREEMENT_DB at the reference distance
    (measurements.link_model.noise_disagreements), showing both densities in dB-Hz and the
    keys behind each: a budget the filter's noise would silently ignore."""
    issues = []
    for i, link in enumerate(simulation.links):
        for miss in noise_disagreements(link):
            term = miss.term
            at = f"{miss.reference_distance_m / 1e3:g} km"
            issues.append(
                scenario.issue(
                    f"links[{i}].{miss.block}.{term.key}",
                    f"{term.quantity} within {NOISE_AGREEMENT_DB:g} dB of what links[{i}]."
                    f"{term.leg} gives at the reference distance, {miss.budget_dbhz:.2f} dB-Hz "
                    f"(C/N0 {miss.c_n0_dbhz:.2f} dB-Hz at {at} from its tx_power_dbw, "
                    "tx_losses_db, tx_gain_dbi, polarisation_loss_db, other_losses_db, "
                    f"rx_g_over_t_db_k and carrier_hz, plus {miss.block}.{term.fraction_key} "
                    f"{term.power_fraction_db:.2f} dB)",
                    f"{term.given_text} ({miss.difference_db:+.2f} dB)",
                    "the filter's noise follows the reference SNRs, not the budget: set "
                    f"links[{i}].noise_from: budget, or make the SNR and the budget agree "
                    "(docs/design/link-budget.md)",
                )
            )
    return issues


def grid_issues(scenario: Scenario, setup: CampaignSetup) -> list[Issue]:
    """The issues of the filter's grid (campaign/grid.py): links' cadences without a common
    step, or a step so small that the grid exceeds MAX_EPOCHS; each names both cadences."""
    links = scenario.links
    cadences = tuple(link.cadence_s for link in links)
    shortest = min(range(len(links)), key=lambda i: cadences[i])
    short = f"links[{shortest}].cadence_s = {cadences[shortest]:.12g} s"
    try:
        step = common_step(cadences)
    except NoCommonStepError as exc:
        other = next(i for i, c in enumerate(cadences) if c == exc.cadence_s)
        return [
            scenario.issue(
                f"links[{other}].cadence_s",
                f"a cadence that is an integer multiple of a step common to every link's "
                f"cadence (within {CADENCE_RTOL:g} relative), as {short} is",
                f"{cadences[other]:.12g} s ({exc})",
                "the filter's grid steps by the cadences' common divisor and takes each link "
                "on every (cadence / step)-th epoch: make the cadences multiples of one step, "
                "e.g. 45 s and 60 s (step 15 s)",
            )
        ]
    n_epochs = epoch_count(setup)
    if n_epochs <= MAX_EPOCHS:
        return []
    duration_s = scenario.duration_s
    coarse = [i for i, n in enumerate(step.strides) if n % step.strides[shortest]]
    if not coarse:  # the shortest cadence divides the others: it is the grid step
        return [
            scenario.issue(
                "duration_s",
                f"at most {MAX_EPOCHS:,} filter epochs (duration_s / the shortest cadence)",
                f"{_count(n_epochs)} epochs ({duration_s:g} s every {step.step_s:g} s)",
                f"shorten duration_s or lengthen links[{shortest}].cadence_s",
            )
        ]
    other = coarse[0]
    return [
        scenario.issue(
            f"links[{other}].cadence_s",
            f"at most {MAX_EPOCHS:,} filter epochs (duration_s / the grid step, the common "
            "step of the links' cadences)",
            f"{_count(n_epochs)} epochs: {cadences[other]:.12g} s and {short} have the common "
            f"step {step.step_s:.6g} s ({duration_s:g} s every {step.step_s:.6g} s)",
            "make the cadences multiples of a longer common step, or shorten duration_s",
        )
    ]
