"""Scenarios from Python: the CLI's hash and placement count, and every bad input of the
CLI's range tests refused as a ValueError naming the same field."""

from __future__ import annotations

import re

import pytest

import skyhaul
from conftest import run_cli

# (TOML, the field the refusal names): the inputs of tests/integration/ranges.rs.
BAD = [
    ("[layout]\ncarrier_ghz = 3000.0\n", "layout.carrier_ghz"),
    ("[layout]\ncarrier_ghz = 0.1\n", "layout.carrier_ghz"),
    ("[macro_bs]\nheight_m = 1000.0\n", "macro_bs.height_m"),
    ("[candidates]\nz_m = [10.0, 301.0]\n", "candidates.z_m"),
    ("[users]\nheight_m = 0.5\n", "users.height_m"),
    ("[layout]\nisd_m = 5000.0\n", "layout.isd_m"),
    ("[macro_bs]\npower_dbm = 100.0\n", "macro_bs.power_dbm"),
    ("[uav]\ndowntilt_deg = 120.0\n", "uav.downtilt_deg"),
    ("[layout]\nnoise_figure_db = -3.0\n", "layout.noise_figure_db"),
    ("[power_control]\nalpha = 1.5\n", "power_control.alpha"),
    ("[link]\ntruncated_max_bps_hz = [0.0, 2.0]\n", "link.truncated_max_bps_hz"),
    ("[mc_area]\nradius_m = 2000.0\n", "mc_area.radius_m"),
    ("[users]\nmin_site_distance_m = 400.0\n", "users.min_site_distance_m"),
    ("[propagation]\nsigma_nlos_db = -1.0\n", "propagation.sigma_nlos_db"),
    ("[phases]\ncount = 0\n", "phases.count"),
    ("[layout]\nbandwidth_hz = inf\n", "layout.bandwidth_hz"),
    ("[reward]\ndrop = nan\n", "reward.drop"),
    ("[link]\ntruncated_attenuation = [0.6, 0.4, 0.5]\n", "link.truncated_attenuation"),
    ("[link]\ntruncated_sinr_min_db = [-10.0]\n", "link.truncated_sinr_min_db"),
    ("[candidates]\nz_m = [20.0, 10.0]\n", "candidates.z_m"),
    ("[candidates.uav2]\ny_m = []\n", "candidates.uav2.y_m"),
    ('[users]\ncount = "many"\n', "users.count"),
    ("teams = { count = -3 }\n", "teams.count"),
    ("[layout]\ncarrier_ghz = [3.5]\n", "layout.carrier_ghz"),
    ('[candidates]\nz_m = [10.0, "high"]\n', "candidates.z_m[1]"),
    ("[propagation]\nshadow_fading = 1\n", "propagation.shadow_fading"),
    ('[link]\nrate = "fast"\n', "link.rate"),
    ("[users]\nheight_m = 12.0\n", "candidates.z_m"),
    ('[propagation]\nuav_access = "itu"\n', "propagation.uav_access"),
    ('[propagation]\na2g_environment = "rural"\n', "propagation.a2g_environment"),
    ("[candidates.uav3]\nx_m = [-428.0, 2000.0]\n", "candidates.uav3"),
    ("[layout]\nisd_m = 400.0\n", "candidates.uav1"),
    ("[teams]\ncount = 40\n", "teams.count"),
    ("[tdd]\ndl1 = 0.5\n", "tdd"),
    ("[agents]\nvalidation_iterations = 0\n", "agents.validation_iterations"),
    ("[agents]\nreplay_capacity = 100\nbatch_size = 200\n", "agents.batch_size"),
    ("[teams]\nspeed_kmh = 1e12\n", "teams.speed_kmh"),
    ("[phases]\ninterval_s = 1e15\n", "phases.interval_s"),
    ("[users]\nno_such_key = 1\n", "no_such_key"),
    ("this is [ not toml\n", "scenario"),
]


@pytest.mark.parametrize("toml,field", BAD)
def test_a_bad_scenario_is_a_value_error_naming_the_field_as_the_cli_does(toml, field, skyhaul_bin, tmp_path):
    with pytest.raises(ValueError) as e:
        skyhaul.Scenario.from_toml(toml)
    msg = str(e.value)
    assert field in msg, msg
    # The CLI refuses the same file with the same message after the file name.
    (tmp_path / "bad.toml").write_text(toml)
    r = run_cli(skyhaul_bin, ["scenario", "check", "bad.toml"], tmp_path)
    assert r.returncode == 1
    assert msg in r.stderr, (msg, r.stderr)
    # From the file, the message names it too.
    with pytest.raises(ValueError) as e2:
        skyhaul.Scenario.from_toml(tmp_path / "bad.toml")
    assert "bad.toml" in str(e2.value) and field in str(e2.value)


def test_hash_and_placements_agree_with_scenario_check(skyhaul_bin, tmp_path):
    (tmp_path / "partial.toml").write_text("[candidates.uav1]\nx_m = [85.0, 257.0]\n")
    r = run_cli(skyhaul_bin, ["scenario", "check", "partial.toml"], tmp_path)
    m = re.search(r"\((\d+) placements, (\d+) phases, hash ([0-9a-f]{12})\)", r.stdout)
    assert m, r.stdout
    s = skyhaul.Scenario.from_toml(tmp_path / "partial.toml")
    assert (s.placements.count, s.phases, s.hash[:12]) == (int(m[1]), int(m[2]), m[3])
    assert s == skyhaul.Scenario.from_toml(str(tmp_path / "partial.toml"))


def test_to_toml_round_trips_and_paper_is_the_default(tmp_path):
    p = skyhaul.Scenario.paper()
    assert skyhaul.Scenario.from_toml(p.to_toml()).hash == p.hash
    assert skyhaul.Scenario.from_toml("paper") == p
    assert skyhaul.Scenario.from_toml("seed = 1\n") == p
    assert skyhaul.Scenario.from_toml("seed = 2\n").hash != p.hash
    assert len(p.hash) == 64


def test_placements_encode_and_decode_are_inverse(small):
    pl = small.placements
    assert pl.count == len(pl) == 512 and pl.counts == (8, 8, 8)
    for i in (0, 1, 8, 63, 511):
        assert pl.encode(pl.decode(i)) == i
    # UAV3 fastest (SPEC.md 3).
    assert pl.decode(1) == (0, 0, 1) and pl.decode(8) == (0, 1, 0)
    pos = pl.positions(9)
    assert pos.shape == (3, 3)
    for m in range(3):
        assert (pos[m] == pl.candidates(m + 1)[pl.decode(9)[m]]).all()
    with pytest.raises(IndexError, match="valid: 0..=511"):
        pl.decode(512)
    with pytest.raises(IndexError):
        pl.decode(-1)
    with pytest.raises(ValueError, match="UAV2 candidate 8 is out of range; valid: 0..=7"):
        pl.encode([0, 8, 0])
    with pytest.raises(ValueError, match="one per UAV"):
        pl.encode([0, 0])
    with pytest.raises(ValueError, match="uav 4"):
        pl.candidates(4)


def test_placements_of_one_and_four_uavs_and_of_a_point_list():
    one = skyhaul.Scenario.from_toml("[candidates]\nuavs = 1\n").placements
    # UAV1's 13 surviving paper grid points at two heights.
    assert one.counts == (26,) and one.count == 26 and one.decode(25) == (25,)
    assert one.positions(3).shape == (1, 3)
    four = skyhaul.Scenario.from_toml(
        "[candidates]\nuavs = 4\nuav4 = { points_m = [[150.0, 240.0], [85.0, 171.0]] }\n"
    ).placements
    assert four.counts[3] == 4 and len(four.counts) == 4
    # The list's order, each point at the two heights.
    assert four.candidates(4).tolist() == [
        [150.0, 240.0, 10.0], [150.0, 240.0, 20.0], [85.0, 171.0, 10.0], [85.0, 171.0, 20.0],
    ]
    i = four.encode([1, 2, 3, 2])
    assert four.decode(i) == (1, 2, 3, 2)
    assert four.positions(i)[3].tolist() == [85.0, 171.0, 10.0]
    with pytest.raises(ValueError, match="uav 5"):
        four.candidates(5)


def test_files_that_cannot_be_read_are_os_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.toml"):
        skyhaul.Scenario.from_toml(tmp_path / "missing.toml")
    with pytest.raises(FileNotFoundError):
        skyhaul.Scenario.from_toml("missing.toml")
    with pytest.raises(OSError):
        skyhaul.Scenario.from_toml(tmp_path)
    with pytest.raises(TypeError):
        skyhaul.Scenario.from_toml(42)
    (tmp_path / "bin.toml").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises((ValueError, OSError)):
        skyhaul.Scenario.from_toml(tmp_path / "bin.toml")
