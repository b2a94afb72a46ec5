"""Link budget and filter noise agree (issue 11): ``noise_from: budget`` derives each sigma from
the legs' C/N0, and a ``reference`` link's SNRs are checked against its budget.

The budget figures are recomputed here by hand from the Table's numbers (Friis, k, the
equations of radiometric.py written out), not through link_budget.py.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from liaison_cli.errors import InputError
from liaison_cli.measurements import error_models, link_budget
from liaison_cli.measurements.link_model import (
    NOISE_AGREEMENT_DB,
    Crosslink,
    NoiseSource,
    RangingMethod,
    evaluate_link,
    noise_disagreements,
)
from liaison_cli.measurements.observables import Observable

C = 299_792_458.0
K_BOLTZMANN = 1.380649e-23
D_REF = 89_000e3

REFERENCE_LINK = Crosslink(
    name="LUMIO-LPF",
    initiator="LPF",
    transponder="LUMIO",
    uplink=link_budget.PAPER_UPLINK,
    downlink=link_budget.PAPER_DOWNLINK,
    ranging_method=RangingMethod.PN,
    pn_ranging=error_models.PAPER_PN_RANGING,
    time_derived_ranging=error_models.PAPER_TIME_DERIVED_RANGING,
    doppler=error_models.PAPER_DOPPLER,
    measurements=(Observable.RANGE, Observable.RANGE_RATE),
)
BUDGET_LINK = dataclasses.replace(REFERENCE_LINK, noise_from=NoiseSource.BUDGET)


def _c_n0_by_hand(leg: link_budget.LinkLeg, distance_m: float) -> float:
    """C/N0 (dB-Hz) = P - L + G - 20 log10(4 pi d f / c) - L_pol - L_other + G/T - 10 log10 k."""
    fspl = 20 * math.log10(4 * math.pi * distance_m * leg.carrier_hz / C)
    return (
        leg.tx_power_dbw - leg.tx_losses_db + leg.tx_gain_dbi - fspl - leg.polarisation_loss_db
        - leg.other_losses_db + leg.rx_g_over_t_db_k - 10 * math.log10(K_BOLTZMANN)
    )  # fmt: skip


def _pn_by_hand(link: Crosslink, distance_m: float) -> float:
    pn = link.pn_ranging
    legs = []
    for leg, fraction in ((link.uplink, pn.uplink_power_fraction_db),
                          (link.downlink, pn.downlink_power_fraction_db)):  # fmt: skip
        p_rc_n0 = 10 ** ((_c_n0_by_hand(leg, distance_m) + fraction) / 10)
        legs.append(C / (8 * pn.range_clock_hz) * math.sqrt(pn.loop_bandwidth_hz / p_rc_n0))
    return math.hypot(*legs)  # RSS, the paper's rule for PN


def test_paper_budgets_give_the_tables_snrs_with_the_default_power_split():
    """The default split ties the Table's 25 dB-Hz to C/N0 32.49 (uplink) and 41.52 dB-Hz
    (downlink) at 89,000 km: no disagreement for PN or Doppler."""
    assert _c_n0_by_hand(link_budget.PAPER_UPLINK, D_REF) == pytest.approx(32.4897, abs=1e-4)
    assert _c_n0_by_hand(link_budget.PAPER_DOWNLINK, D_REF) == pytest.approx(41.5206, abs=1e-4)
    assert noise_disagreements(REFERENCE_LINK) == ()


def test_budget_sigma_equals_the_reference_sigma_at_the_reference_distance():
    """Where budget and SNRs agree, the two sources give one sigma: PN 2.98 m, Doppler
    0.97 mm/s (Table radioparam), and the hand-computed budget figure."""
    pn_reference = REFERENCE_LINK.sigma_range_m(D_REF)
    pn_budget = BUDGET_LINK.sigma_range_m(D_REF)
    assert pn_budget == pytest.approx(pn_reference, rel=1e-12)
    assert pn_budget == pytest.approx(_pn_by_hand(BUDGET_LINK, D_REF), rel=1e-12)
    assert pn_budget == pytest.approx(2.98, abs=0.005)
    rate_reference = REFERENCE_LINK.sigma_range_rate_m_s(D_REF)
    assert BUDGET_LINK.sigma_range_rate_m_s(D_REF) == pytest.approx(rate_reference, rel=1e-12)
    assert rate_reference * 1e3 == pytest.approx(0.97, abs=0.005)


def test_budget_sigma_follows_the_path_loss_like_the_reference_one():
    """Away from the reference distance both move with -20 log10(d / d_ref): PN as d."""
    d = np.array([31_000e3, 50_000e3, 86_906e3])
    np.testing.assert_allclose(BUDGET_LINK.sigma_range_m(d), REFERENCE_LINK.sigma_range_m(d), 1e-12)
    np.testing.assert_allclose(
        BUDGET_LINK.sigma_range_m(d), [_pn_by_hand(BUDGET_LINK, x) for x in d], rtol=1e-12
    )


def _louder(link: Crosslink, db: float, legs=("uplink", "downlink")) -> Crosslink:
    changes = {
        leg: dataclasses.replace(
            getattr(link, leg), tx_power_dbw=getattr(link, leg).tx_power_dbw + db
        )
        for leg in legs
    }
    return dataclasses.replace(link, **changes)


def test_3_db_more_power_lowers_the_budget_sigmas_as_the_models_say():
    """+3 dB on both legs: every SNR +3 dB, so PN and Doppler sigmas (inverse square roots of
    linear SNRs, eqs. rsigma and rvsigma) fall by 10^(-3/20), time-derived ranging (inverse in
    Es/N0, eq. tdrange) by 10^(-3/10). The reference link does not move."""
    louder = _louder(BUDGET_LINK, 3.0)
    td = dataclasses.replace(BUDGET_LINK, ranging_method=RangingMethod.TIME_DERIVED)
    for d in (D_REF, 40_000e3):
        assert louder.sigma_range_m(d) / BUDGET_LINK.sigma_range_m(d) == pytest.approx(
            10 ** (-3 / 20), rel=1e-12
        )
        assert louder.sigma_range_rate_m_s(d) / BUDGET_LINK.sigma_range_rate_m_s(d) == (
            pytest.approx(10 ** (-3 / 20), rel=1e-12)
        )
        td_louder = _louder(td, 3.0)
        assert td_louder.sigma_range_m(d) / td.sigma_range_m(d) == pytest.approx(
            10 ** (-3 / 10), rel=1e-12
        )
    reference_louder = _louder(REFERENCE_LINK, 3.0)
    assert reference_louder.sigma_range_m(D_REF) == REFERENCE_LINK.sigma_range_m(D_REF)


def test_3_db_more_on_the_uplink_only_lowers_its_leg_of_the_rss():
    """PN: the uplink one-way sigma falls by 10^(-3/20), the downlink one stays; their RSS is
    the two-way sigma (hand computation)."""
    louder = _louder(BUDGET_LINK, 3.0, legs=("uplink",))
    assert louder.sigma_range_m(D_REF) == pytest.approx(_pn_by_hand(louder, D_REF), rel=1e-12)
    one_way = BUDGET_LINK.sigma_range_m(D_REF) / math.sqrt(2)  # equal legs at the reference
    assert louder.sigma_range_m(D_REF) == pytest.approx(
        math.hypot(one_way * 10 ** (-3 / 20), one_way), rel=1e-12
    )


def test_reference_link_whose_budget_moved_disagrees_with_both_numbers():
    """+3 dB of uplink power on a reference link: its P_rc/N0 and P_C/N0 (25 dB-Hz given)
    are 28 dB-Hz by the budget; the downlink terms still agree."""
    misses = noise_disagreements(_louder(REFERENCE_LINK, 3.0, legs=("uplink",)))
    assert {(m.block, m.term.key) for m in misses} == {
        ("ranging.pn", "uplink_ranging_to_noise_dbhz"),
        ("doppler", "uplink_carrier_to_noise_dbhz"),
    }
    for miss in misses:
        assert miss.term.given_dbhz == 25.0
        assert miss.budget_dbhz == pytest.approx(28.0, abs=1e-9)
        assert miss.difference_db == pytest.approx(-3.0, abs=1e-9)


def test_only_the_models_that_feed_the_measurements_are_checked():
    """A PN range-only link is not refused for its (unused) time-derived or Doppler SNRs, a
    given sigma needs no SNR, and a budget link has no reference to disagree with."""
    louder = _louder(REFERENCE_LINK, 3.0, legs=("uplink",))
    range_only = dataclasses.replace(louder, measurements=(Observable.RANGE,))
    assert [m.block for m in noise_disagreements(range_only)] == ["ranging.pn"]
    given = dataclasses.replace(range_only, given_sigma_range_m=3.0)
    assert noise_disagreements(given) == ()
    assert noise_disagreements(dataclasses.replace(louder, noise_from=NoiseSource.BUDGET)) == ()


def test_tolerance_is_0_1_db():
    """0.09 dB more power agrees, 0.11 dB does not."""
    assert NOISE_AGREEMENT_DB == 0.1
    assert noise_disagreements(_louder(REFERENCE_LINK, 0.09)) == ()
    assert len(noise_disagreements(_louder(REFERENCE_LINK, 0.11))) == 4


def test_papers_time_derived_uplink_needs_0_82_db_more_than_its_budget():
    """Es/N0 = -1 dB at 2700 symbol/s is a data density of 33.31 dB-Hz; the 3 dBW uplink
    gives 32.49 dB-Hz with all its power in the data (docs/design/link-budget.md)."""
    td = dataclasses.replace(
        REFERENCE_LINK, ranging_method=RangingMethod.TIME_DERIVED, measurements=(Observable.RANGE,)
    )
    (miss,) = noise_disagreements(td)
    assert miss.term.key == "uplink_es_n0_db" and miss.term.power_fraction_db == 0.0
    assert miss.term.given_dbhz == pytest.approx(-1 + 10 * math.log10(2700), abs=1e-12)
    assert miss.difference_db == pytest.approx(0.824, abs=1e-3)
    assert noise_disagreements(_louder(td, 0.82, legs=("uplink",))) == ()


def test_evaluation_reports_every_method_from_the_budget():
    """liaison linkbudget's sigmas of a budget link are the budget's, for both methods."""
    louder = _louder(BUDGET_LINK, 3.0)
    at = evaluate_link(louder, D_REF)
    assert at.pn_range_sigma_m == pytest.approx(2.9802 * 10 ** (-3 / 20), rel=1e-4)
    assert at.time_derived_range_sigma_m == pytest.approx(
        louder.method_sigma_range_m(RangingMethod.TIME_DERIVED, D_REF), rel=1e-15
    )


def test_budget_noise_needs_a_budget_and_fractions_are_shares():
    with pytest.raises(InputError, match="noise_from"):
        dataclasses.replace(
            BUDGET_LINK,
            uplink=None,
            downlink=None,
            given_sigma_range_m=3.0,
            given_sigma_range_rate_m_s=1e-3,
        )
    with pytest.raises(InputError, match="<= 0 dB"):
        dataclasses.replace(error_models.PAPER_PN_RANGING, uplink_power_fraction_db=0.5)
