"""`liaison estimate` on imported tracking data (issue 13 item 4): a TDM made from run 0 of a
campaign, read back through our reader, filtered by campaign/estimate.py, must give run 0 back;
outliers must be edited out.

References: run 0 of the campaign itself (the same kernel on the same data is the oracle; the
a-priori estimate through an OPM in EME2000 and back is the independent path), and the clean
run for the outliers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from ccsds_messages import header
from estimate_helpers import campaign_P0, run0_estimates

from liaison_cli.campaign.estimate import estimate, state_frame
from liaison_cli.campaign.monte_carlo import run_campaign
from liaison_cli.ccsds import Epochs, Opm, parse_opm, parse_tdm, write_opm, write_tdm
from liaison_cli.ccsds.export import tdm_from_measurements
from liaison_cli.scenario import load_scenario_text
from liaison_cli.scenario.assemble import assemble_campaign
from liaison_cli.scenario.tracking_reader import (
    initial_estimate_from_opms,
    tdb_seconds_since,
    tracking_from_tdm,
)

BASELINE = Path(__file__).parents[3] / "scenarios" / "paper" / "bias_estimated.yaml"
#: Six hours of the paper's estimated-bias case (13 states: the bias is estimated too).
SHORT = (
    BASELINE.read_text()
    .replace("duration_s: 1209600.0", "duration_s: 21600.0")
    .replace("after_day: 6", "after_day: 0.1")
)


@pytest.fixture(scope="module")
def setup():
    assert "duration_s: 21600.0" in SHORT
    return assemble_campaign(load_scenario_text(SHORT))[0]


@pytest.fixture(scope="module")
def campaign(setup):
    return run_campaign(setup, n_runs=2, seed=11)


def tdb_reference(setup) -> Epochs:
    """The scenario epoch as TDB text to 9 digits: TDM epochs offset from it are exact."""
    return Epochs.parse_one(setup.epoch.tdb_iso(decimals=9), "TDB")


def links_of(setup) -> dict[str, tuple[str, str]]:
    names = setup.spacecraft
    return {
        o.name.rpartition(".")[0]: (names[o.spec.initiator], names[o.spec.transponder])
        for o in setup.observables
    }


def tdm_text(setup, campaign, values=None) -> str:
    """Run 0's measurements (or ``values``) as TDM text, through the library's writer."""
    tdm = tdm_from_measurements(
        header=header(),
        epoch=tdb_reference(setup),
        t_s=campaign.measurement_t_s,
        observable_names=campaign.observable_names,
        values=campaign.measurement_values[0] if values is None else values,
        sigmas=campaign.measurement_sigma,
        links=links_of(setup),
        decimals=9,
    )
    return write_tdm(tdm)


def read_back(setup, text: str):
    return tracking_from_tdm(setup, parse_tdm(text), file="run0.tdm", text=text)


def opm_of_run0(setup, campaign, name: str) -> str:
    """Run 0's initial estimate and a-priori covariance of spacecraft ``name`` as an OPM in
    EME2000 (the scenario's map: crtbp_to_eme2000 or the frame bias; the covariance with
    that map's Jacobian by this test's own central differences)."""
    to_eme2000 = state_frame(setup).to_eme2000
    s = setup.spacecraft.index(name)
    x0 = run0_estimates(campaign)[0, 6 * s : 6 * s + 6]
    state = to_eme2000(x0[None], np.zeros(1))[0]
    steps = np.array([1e3] * 3 + [1e-3] * 3)
    J = np.stack(
        [
            (
                to_eme2000((x0 + d)[None], np.zeros(1))[0]
                - to_eme2000((x0 - d)[None], np.zeros(1))[0]
            )
            / (2 * h)
            for d, h in zip(np.diag(steps), steps, strict=True)
        ],
        axis=1,
    )
    sd = [setup.filter.position_sigma_m] * 3 + [setup.filter.velocity_sigma_m_s] * 3
    cov = J @ np.diag(np.square(sd)) @ J.T
    opm = Opm(
        header=header(),
        object_name=name,
        object_id=name,
        center_name="EARTH",
        ref_frame="EME2000",
        epoch=tdb_reference(setup),
        state_si=state,
        covariance_si=0.5 * (cov + cov.T),
    )
    return write_opm(opm)


def test_tdm_times_are_the_campaign_grid(setup, campaign):
    data = read_back(setup, tdm_text(setup, campaign))
    measured = np.isfinite(campaign.measurement_values[0]).any(axis=1)
    assert np.array_equal(np.unique(data.t_s), campaign.measurement_t_s[measured])


def test_utc_epochs_convert_to_tdb_seconds(setup):
    # independent path: liaison_cli.time.Epoch (scalar ERFA) of the same UTC text
    from liaison_cli.time import Epoch

    texts = ["2024-04-18T21:00:00", "2024-04-19T03:17:42.125", "2024-05-02T21:00:00"]
    got = tdb_seconds_since(Epochs.parse(texts, "UTC"), setup.epoch)
    want = [Epoch.from_utc(t).seconds_since(setup.epoch) for t in texts]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-8)
    assert got[0] == pytest.approx(0.0, abs=1e-8)
    # many epochs take the interpolated TDB - TT (hourly nodes): still within 10 ns
    many = Epochs.parse_one("2024-04-18T21:00:00", "UTC").offset_by(
        np.linspace(0.0, 14 * 86400.0, 301), decimals=3
    )
    got = tdb_seconds_since(many, setup.epoch)
    want = [Epoch.from_utc(t).seconds_since(setup.epoch) for t in many.format()]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-8)


def test_estimate_gives_run0_covariance(setup, campaign):
    """From the scenario's a priori (its initial states, not run 0's drawn ones): the final
    1-sigma of every state is run 0's to 1e-3 (the EKF linearises about another estimate)."""
    result = estimate(setup, read_back(setup, tdm_text(setup, campaign)))
    assert result.ok
    assert np.array_equal(result.t_s, campaign.t_s)
    rel = np.abs(result.sigmas[-1] / campaign.sigmas[0, -1] - 1)
    assert rel.max() < 1e-3, rel.max()


def test_estimate_from_run0_opm_gives_run0_estimate(setup, campaign):
    """Started from run 0's initial estimate, written as OPMs in EME2000 and read back: the
    whole history is run 0's to 1e-6 of its sigma, the covariance to 1e-6 relative."""
    opms = []
    for name in setup.spacecraft:
        text = opm_of_run0(setup, campaign, name)
        opms.append((parse_opm(text), f"{name}.opm"))
    x0, P0 = initial_estimate_from_opms(setup, opms)
    n_dyn = x0.size
    run0 = run0_estimates(campaign)
    sd = np.sqrt(np.diag(P0))
    np.testing.assert_allclose(sd, np.sqrt(np.diag(campaign_P0(setup)))[:n_dyn], rtol=1e-9)
    assert np.max(np.abs(x0 - run0[0, :n_dyn]) / sd) < 1e-9
    result = estimate(setup, read_back(setup, tdm_text(setup, campaign)), x0_dyn=x0, P0_dyn=P0)
    assert result.ok
    off = np.abs(result.estimates - run0) / campaign.sigmas[0]
    assert off.max() < 1e-6, off.max()
    np.testing.assert_allclose(result.sigmas, campaign.sigmas[0], rtol=1e-6)
    # the pre-fit residuals are run 0's innovations
    np.testing.assert_allclose(
        result.prefit,
        campaign.residuals[0],
        rtol=0,
        atol=1e-6 * float(np.nanmin(result.measurement_sigma)),
    )


def test_postfit_residuals_are_smaller_and_noise_like(setup, campaign):
    result = estimate(setup, read_back(setup, tdm_text(setup, campaign)))
    used = np.isfinite(result.nis)
    normalised = result.postfit[used] / result.measurement_sigma[used]
    # after the first hour the estimate has converged: post-fit residuals are noise
    late = used & (result.measurement_t_s[:, None] > 3600.0)
    post = result.postfit[late] / result.measurement_sigma[late]
    pre = result.prefit[late] / result.measurement_sigma[late]
    assert np.sqrt(np.mean(post**2)) < np.sqrt(np.mean(pre**2))
    assert 0.5 < np.sqrt(np.mean(post**2)) < 1.2
    assert result.residual_summary()["used"] == int(used.sum()) == normalised.size
    assert result.residual_summary()["rejected"] == 0


def test_outliers_are_edited_out(setup, campaign):
    """1 % of the measurements at 50 sigma (after the first half hour, when the innovation
    sigma has fallen below 10 measurement sigmas so that a 5-sigma edit can see them): every
    one rejected, no clean one, and the final errors within 1.5x of the clean run's."""
    values = campaign.measurement_values[0].copy()
    sigma = campaign.measurement_sigma
    rng = np.random.default_rng(2026)
    k, j = np.nonzero(np.isfinite(values) & (campaign.measurement_t_s[:, None] > 1800.0))
    pick = rng.choice(k.size, size=max(1, round(0.01 * np.isfinite(values).sum())), replace=False)
    values[k[pick], j[pick]] += 50.0 * sigma[k[pick], j[pick]] * rng.choice([-1.0, 1.0], pick.size)
    clean = estimate(setup, read_back(setup, tdm_text(setup, campaign)))
    dirty = estimate(setup, read_back(setup, tdm_text(setup, campaign, values)))
    assert dirty.ok
    expected = np.zeros_like(dirty.edited)
    expected[k[pick], j[pick]] = True
    assert np.array_equal(dirty.edited, expected)
    assert dirty.residual_summary()["rejected"] == pick.size
    for name, row in dirty.spacecraft_summary().items():
        ref = clean.spacecraft_summary()[name]
        assert row["position_error_final_m"] <= 1.5 * ref["position_error_final_m"]
        assert row["velocity_error_final_m_s"] <= 1.5 * ref["velocity_error_final_m_s"]
    # without editing the same outliers spoil the estimate (the test has teeth)
    unedited = estimate(
        setup, read_back(setup, tdm_text(setup, campaign, values)), edit_sigma=999.0
    )
    worse = [
        unedited.spacecraft_summary()[n]["position_error_final_m"]
        > 1.5 * clean.spacecraft_summary()[n]["position_error_final_m"]
        for n in setup.spacecraft
    ]
    assert any(worse)
