"""The observability/ group records its scenario, and write_observability refuses to put it in a
file of another scenario, or over a file that is not a results file, unless forced."""

from __future__ import annotations

import hashlib
from pathlib import Path

import h5py
import pytest

from liaison_cli.campaign.observability import study_observability
from liaison_cli.errors import OutputPathError, ResultsFileError
from liaison_cli.results import (
    check_observability_output,
    has_observability,
    read_campaign,
    read_observability,
    write_observability,
)
from liaison_cli.scenario import load_scenario
from liaison_cli.scenario.assemble import assemble_campaign

REPO = Path(__file__).resolve().parents[3]
BASELINE = REPO / "scenarios" / "paper" / "baseline.yaml"


def _text(name: str) -> str:
    """The paper baseline cut to 2 h and 2 runs, named ``name``."""
    text = BASELINE.read_text()
    text = text.replace("duration_s: 1209600.0", "duration_s: 7200.0")
    text = text.replace("runs: 100 ", "runs: 2 ").replace("after_day: 6 ", "after_day: 0.04 ")
    return text.replace("name: paper-baseline", f"name: {name}")


def _fingerprint(text: str) -> str:  # what Scenario.fingerprint is: a SHA-256 hex string
    return hashlib.sha256(text.encode()).hexdigest()


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenario") / "a.yaml"
    path.write_text(_text("scenario-a"))
    setup, _ = assemble_campaign(load_scenario(path))
    return study_observability(setup, window_s=3600.0, window_step_s=1800.0)


A, B = _text("scenario-a"), _text("scenario-b")


def _write(path: Path, study, text: str = A, **options) -> Path:
    return write_observability(
        path,
        study,
        scenario_text=text,
        resolved_parameters={},
        software_version="0.1.0",
        **options,
    )


def _campaign_of(synthetic, path: Path, text: str, fingerprint: str | None) -> Path:
    return synthetic.write_campaign(
        path,
        synthetic._synthetic_result(),
        scenario_text=text,
        resolved_parameters={},
        software_version="0.1.0",
        scenario_fingerprint=fingerprint,
    )


def test_the_group_goes_into_a_campaign_of_the_same_scenario(tmp_path, study, synthetic):
    out = _campaign_of(synthetic, tmp_path / "r.h5", A, _fingerprint(A))
    assert read_campaign(out).scenario_fingerprint == _fingerprint(A)
    _write(out, study, scenario_fingerprint=_fingerprint(A))
    stored = read_observability(out)
    assert stored.scenario_fingerprint == _fingerprint(A)
    assert stored.scenario_name == "scenario-a"
    assert read_campaign(out).result.n_runs == 5  # the campaign is kept
    assert has_observability(out)


def test_a_campaign_of_another_scenario_is_refused_unless_forced(tmp_path, study, synthetic):
    out = _campaign_of(synthetic, tmp_path / "r.h5", B, _fingerprint(B))
    with h5py.File(out, "a") as file:
        file.attrs["scenario_name"] = "scenario-b"
    before = out.read_bytes()
    with pytest.raises(ResultsFileError) as error:
        _write(out, study, scenario_fingerprint=_fingerprint(A))
    message = str(error.value)
    assert "\n" not in message
    assert f"{out} holds results of scenario 'scenario-b', not of scenario 'scenario-a'" in message
    assert "choose another --output, or pass --force" in message
    assert out.read_bytes() == before and not has_observability(out)
    _write(out, study, scenario_fingerprint=_fingerprint(A), force=True)
    assert read_observability(out).scenario_fingerprint == _fingerprint(A)
    assert read_campaign(out).scenario_fingerprint == _fingerprint(B)  # each says its own


def test_without_fingerprints_the_scenario_texts_decide(tmp_path, study, synthetic):
    """Files written before fingerprints: the stored scenario text is compared."""
    same = _campaign_of(synthetic, tmp_path / "same.h5", A, None)
    _write(same, study, scenario_fingerprint=_fingerprint(A))
    assert has_observability(same)
    other = _campaign_of(synthetic, tmp_path / "other.h5", B, None)
    with pytest.raises(ResultsFileError, match="its scenario text differs"):
        _write(other, study)
    # a fingerprinted file and a caller without one: the texts decide too
    fingerprinted = _campaign_of(synthetic, tmp_path / "fp.h5", A, _fingerprint(A))
    assert check_observability_output(fingerprinted, scenario_name="scenario-a", scenario_text=A)
    with pytest.raises(ResultsFileError):
        check_observability_output(fingerprinted, scenario_name="scenario-b", scenario_text=B)


def test_a_file_that_is_not_results_is_not_replaced_unless_forced(tmp_path, study):
    notes = tmp_path / "scenario.yaml"
    notes.write_text("name: precious\n")
    with pytest.raises(OutputPathError) as error:
        _write(notes, study)
    assert f"{notes} exists and is not an HDF5 file" in str(error.value)
    assert "pass --force to replace it" in str(error.value)
    assert notes.read_text() == "name: precious\n"
    _write(notes, study, scenario_fingerprint=_fingerprint(A), force=True)
    assert read_observability(notes).scenario_fingerprint == _fingerprint(A)


def test_a_new_file_records_the_fingerprint_at_its_root(tmp_path, study):
    out = _write(tmp_path / "o.h5", study, scenario_fingerprint=_fingerprint(A))
    with h5py.File(out, "r") as file:
        assert file.attrs["scenario_fingerprint"] == _fingerprint(A)
        assert file["scenario/text"].asstr()[()] == A
    assert not check_observability_output(
        tmp_path / "new.h5", scenario_name="scenario-a", scenario_text=A
    )
    assert check_observability_output(  # rewriting its own group: extended
        out, scenario_name="scenario-a", scenario_text=A, scenario_fingerprint=_fingerprint(A)
    )
    _write(out, study, scenario_fingerprint=_fingerprint(A))  # the group replaced
    with h5py.File(out, "r") as file:
        assert list(file).count("observability") == 1
