"""`skyhaul links` from outside: SPEC.md 4 and 4.1 written out again here with the math
module, straight from the SPEC's text, and every column the CLI prints compared with it,
for the UAVs above 22.5 m (TR 36.777 UMa-AV on backhaul and access links, Al-Hourani's
air-to-ground model in each environment), for the ground links, under both profiles."""

from __future__ import annotations

import collections
import csv
import math

import pytest

from conftest import run_cli

C = 299_792_458.0  # speed of light [m/s]
FC_GHZ = 3.5  # the default scenario's carrier
MACRO_H = 32.0  # the macro BS height of the backhaul rows
USER_H = 1.5  # the user height of the access rows

# SPEC.md 4.1: (a, b, eta_LOS dB, eta_NLOS dB) of each a2g environment.
A2G = {
    "suburban": (4.88, 0.43, 0.1, 21.0),
    "urban": (9.61, 0.16, 1.0, 20.0),
    "dense_urban": (12.08, 0.11, 1.6, 23.0),
    "highrise_urban": (27.23, 0.08, 2.3, 34.0),
}

# UAV heights on both sides of 22.5 m, of 100 m (where UMa-AV's P_LOS becomes 1) and of the
# macro's 32 m, up to the 300 m limit; and 2-D distances from straight below (0 m) through
# the 10 m minimum of profile 38901, the 18 m LOS edge and UMa-AV's d1 to 4 km.
UAV_HEIGHTS = [10.0, 20.0, 22.5, 22.6, 25.0, 32.0, 40.0, 60.0, 99.0, 100.0, 100.5, 150.0, 220.0, 300.0]
D2D = [0.0, 3.0, 9.5, 10.0, 17.9, 18.0, 25.0, 60.0, 150.0, 218.5, 400.0, 1000.0, 2500.0, 4000.0]


def p_los_uma(d2d, h_ut):
    """Eq. 1-2 with the clip to 1 (SPEC.md 4)."""
    if d2d <= 18.0:
        return 1.0
    c = 0.0 if h_ut <= 13.0 else ((h_ut - 13.0) / 10.0) ** 1.5
    base = 18.0 / d2d + math.exp(-d2d / 63.0) * (1.0 - 18.0 / d2d)
    return min(1.0, base * (1.0 + c * 5.0 / 4.0 * (d2d / 100.0) ** 3 * math.exp(-d2d / 150.0)))


def pl_los_uma(d3d, fc):
    """Eq. 3 [dB]; also UMa-AV's PL_LOS (SPEC.md 4.1)."""
    return 28.0 + 22.0 * math.log10(d3d) + 20.0 * math.log10(fc)


def pl_nlos_uma(d3d, fc, h_ut):
    """Eq. 4 [dB]."""
    return 13.54 + 39.08 * math.log10(d3d) + 20.0 * math.log10(fc) - 0.6 * (h_ut - 1.5)


def pl_los_38901(d2d, d3d, fc, h_bs, h_ut):
    """TR 38.901 Table 7.4.1-1 UMa LOS with the breakpoint, h_E = 1 m [dB]."""
    d_bp = 4.0 * (h_bs - 1.0) * (h_ut - 1.0) * fc * 1e9 / C
    if d2d <= d_bp:
        return pl_los_uma(d3d, fc)
    return 28.0 + 40.0 * math.log10(d3d) + 20.0 * math.log10(fc) - 9.0 * math.log10(d_bp**2 + (h_bs - h_ut) ** 2)


def distances(bs, ut, clamp):
    d2d = math.hypot(bs[0] - ut[0], bs[1] - ut[1])
    if clamp:
        d2d = max(d2d, 10.0)
    return d2d, math.hypot(d2d, bs[2] - ut[2])


def averaged(d2d, d3d, p, los, nlos):
    """Eq. 5: the columns d2d, d3d, p_los, pl_los_db, pl_nlos_db, pl_db."""
    return [d2d, d3d, p, los, nlos, p * los + (1.0 - p) * nlos]


def ground(bs, ut, profile, fc):
    """SPEC.md 4: the higher end is the BS."""
    if ut[2] > bs[2]:
        bs, ut = ut, bs
    d2d, d3d = distances(bs, ut, profile == "38901")
    if profile == "paper":
        los, nlos = pl_los_uma(d3d, fc), pl_nlos_uma(d3d, fc, ut[2])
    else:
        los = pl_los_38901(d2d, d3d, fc, bs[2], ut[2])
        nlos = max(los, pl_nlos_uma(d3d, fc, ut[2]))
    return averaged(d2d, d3d, p_los_uma(d2d, ut[2]), los, nlos)


def uma_av(uav, other, profile, fc):
    """SPEC.md 4.1, TR 36.777 UMa-AV of the UAV at uav[2], combined as the profile combines:
    under 38901 PL_NLOS = max(PL_LOS, PL_NLOS), and its 10 m minimum of d2D (Table
    7.4.1-1's range) holds for every link of the profile."""
    h = uav[2]
    d2d, d3d = distances(uav, other, profile == "38901")
    if h > 100.0:
        p = 1.0
    else:
        p1 = 4300.0 * math.log10(h) - 3800.0
        d1 = max(460.0 * math.log10(h) - 700.0, 18.0)
        p = 1.0 if d2d <= d1 else d1 / d2d + math.exp(-d2d / p1) * (1.0 - d1 / d2d)
    los = pl_los_uma(d3d, fc)
    nlos = -17.5 + (46.0 - 7.0 * math.log10(h)) * math.log10(d3d) + 20.0 * math.log10(40.0 * math.pi * fc / 3.0)
    if profile == "38901":
        nlos = max(los, nlos)
    return averaged(d2d, d3d, p, los, nlos)


def a2g(uav, user, env, fc):
    """SPEC.md 4.1, Al-Hourani 2014: free space plus the environment's excess losses; no
    2-D minimum (straight below the UAV the elevation is 90 degrees)."""
    a, b, eta_los, eta_nlos = A2G[env]
    d2d, d3d = distances(uav, user, clamp=False)
    theta = math.degrees(math.atan2(uav[2] - user[2], d2d))
    p = 1.0 / (1.0 + a * math.exp(-b * (theta - a)))
    fspl = 20.0 * math.log10(4.0 * math.pi * fc * 1e9 * d3d / C)
    return averaged(d2d, d3d, p, fspl + eta_los, fspl + eta_nlos)


def expected(row, profile, access, fc=FC_GHZ):
    """The six output columns of one input row (dict of the CSV's cells)."""
    bs = tuple(float(row[k]) for k in ("bs_x", "bs_y", "bs_h"))
    ut = tuple(float(row[k]) for k in ("ut_x", "ut_y", "ut_h"))
    end = row.get("uav_end", "")
    if end == "bs" and access != "36777":
        return a2g(bs, ut, access, fc)
    uav = {"bs": bs, "ut": ut}.get(end)
    if uav is not None and uav[2] > 22.5:
        return uma_av(uav, ut if end == "bs" else bs, profile, fc)
    # Up to 22.5 m SPEC.md 4 is unchanged: the UAV is the BS of its access links and the UT
    # of its backhaul (the rows put it below the macro and above the user, as the ground
    # rule would).
    return ground(bs, ut, profile, fc)


def link_rows():
    """Backhaul (the macro at 32 m, uav_end = ut) and access (the user at 1.5 m, uav_end =
    bs) rows at every height and distance, a few ground rows (empty uav_end), off the axes
    so that both coordinates count."""
    rows = []
    for h in UAV_HEIGHTS:
        for k, d in enumerate(D2D):
            ang = 0.3 + 0.7 * k
            dx, dy = d * math.cos(ang), d * math.sin(ang)
            if (d, h) != (0.0, MACRO_H):  # not the macro itself: SPEC.md 4 needs d3D > 0
                rows.append(dict(bs_x=100.0 + dx, bs_y=-50.0 + dy, bs_h=MACRO_H, ut_x=100.0, ut_y=-50.0, ut_h=h, uav_end="ut"))
            rows.append(dict(bs_x=-20.0, bs_y=35.0, bs_h=h, ut_x=-20.0 + dx, ut_y=35.0 + dy, ut_h=USER_H, uav_end="bs"))
    for d in D2D:
        rows.append(dict(bs_x=0.0, bs_y=0.0, bs_h=MACRO_H, ut_x=d, ut_y=d / 2, ut_h=USER_H, uav_end=""))
        # A UAV at 20 m with its end not named: the ground rule, the macro the BS.
        rows.append(dict(bs_x=d, bs_y=0.0, bs_h=20.0, ut_x=0.0, ut_y=0.0, ut_h=MACRO_H, uav_end=""))
    return rows


def write_rows(path, rows, columns):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})


def links(bin, cwd, args):
    r = run_cli(bin, ["links", *args], cwd)
    assert r.returncode == 0, r.stderr
    with open(cwd / args[args.index("--out") + 1], newline="") as f:
        return list(csv.DictReader(f))


OUT = ["d2d", "d3d", "p_los", "pl_los_db", "pl_nlos_db", "pl_db"]
COLUMNS = ["bs_x", "bs_y", "bs_h", "ut_x", "ut_y", "ut_h", "uav_end"]


def assert_rows(got, rows, profile, access, fc=FC_GHZ):
    assert len(got) == len(rows)
    for i, (g, r) in enumerate(zip(got, rows)):
        want = expected(r, profile, access, fc)
        for name, w in zip(OUT, want):
            v = float(g[name])
            tol = 1e-12 if name == "p_los" else 1e-9
            assert abs(v - w) <= tol, f"row {i} {r} ({profile}, {access}) {name}: cli {v} python {w}"


CASES = [
    # (scenario file text or None for the default, profile, access model, carrier)
    pytest.param(None, "paper", "36777", FC_GHZ, id="default"),
    pytest.param(None, "38901", "36777", FC_GHZ, id="38901"),
    pytest.param('[propagation]\nuav_access = "36777"\n[layout]\ncarrier_ghz = 2.0\n', "paper", "36777", 2.0, id="36777-2GHz"),
    *[pytest.param(f'[propagation]\nuav_access = "a2g"\na2g_environment = "{e}"\n', "paper", e, FC_GHZ, id=f"a2g-{e}") for e in A2G],
    pytest.param('[propagation]\nuav_access = "a2g"\n', "paper", "urban", FC_GHZ, id="a2g-default-environment"),
    pytest.param('[propagation]\nuav_access = "a2g"\na2g_environment = "dense_urban"\n', "38901", "dense_urban", FC_GHZ, id="a2g-dense_urban-38901"),
]


@pytest.mark.parametrize("scenario,profile,access,fc", CASES)
def test_links_match_spec_4_1_written_out_in_python(skyhaul_bin, tmp_path, scenario, profile, access, fc):
    rows = link_rows()
    write_rows(tmp_path / "in.csv", rows, COLUMNS)
    args = ["--input", "in.csv", "--out", "out.csv", "--profile", profile]
    if scenario is not None:
        (tmp_path / "s.toml").write_text(scenario)
        args += ["--scenario", "s.toml"]
    got = links(skyhaul_bin, tmp_path, args)
    assert [g["uav_end"] for g in got] == [r["uav_end"] for r in rows]
    assert_rows(got, rows, profile, access, fc)
    # The rows reach every branch of UMa-AV's P_LOS: 1 within d1, below 1 beyond it up to
    # 100 m, 1 everywhere above.
    p_los = collections.defaultdict(set)
    for g, r in zip(got, rows):
        if r["uav_end"] == "ut":
            p_los[r["ut_h"]].add(float(g["p_los"]))
    assert 1.0 in p_los[60.0] and min(p_los[60.0]) < 0.5 and p_los[150.0] == {1.0}


@pytest.mark.parametrize("profile", ["paper", "38901"])
def test_links_without_the_column_or_with_it_empty_are_the_ground_model(skyhaul_bin, tmp_path, profile):
    rows = [dict(r, uav_end="") for r in link_rows()]
    write_rows(tmp_path / "empty.csv", rows, COLUMNS)
    write_rows(tmp_path / "none.csv", rows, COLUMNS[:-1])
    (tmp_path / "a2g.toml").write_text('[propagation]\nuav_access = "a2g"\n')
    for name in ("empty", "none"):
        # The access model is for links with a UAV end: it changes nothing here.
        for scenario in ([], ["--scenario", "a2g.toml"]):
            args = ["--input", f"{name}.csv", "--out", f"{name}-out.csv", "--profile", profile, *scenario]
            got = links(skyhaul_bin, tmp_path, args)
            assert_rows(got, rows, profile, "36777")
    # Up to 22.5 m naming the UAV end changes nothing (SPEC.md 4.1): the same text, bit for
    # bit, as the ground rule's; above 22.5 m every named row differs.
    named = link_rows()
    write_rows(tmp_path / "named.csv", named, COLUMNS)
    write_rows(tmp_path / "unnamed.csv", named, COLUMNS[:-1])
    a = links(skyhaul_bin, tmp_path, ["--input", "named.csv", "--out", "a.csv", "--profile", profile])
    b = links(skyhaul_bin, tmp_path, ["--input", "unnamed.csv", "--out", "b.csv", "--profile", profile])
    low = high = 0
    for r, x, y in zip(named, a, b):
        h = r["bs_h"] if r["uav_end"] == "bs" else r["ut_h"]
        same = [x[c] for c in OUT] == [y[c] for c in OUT]
        if r["uav_end"] == "" or h <= 22.5:
            assert same, (r, x, y)
            low += 1
        else:
            assert x["pl_nlos_db"] != y["pl_nlos_db"], (r, x, y)
            high += 1
    assert low > 50 and high > 200


def test_the_python_reading_matches_the_hand_values_of_the_rust_tests():
    # tests/integration/aerial.rs's hand values (SPEC.md 4.1 at 3.5 GHz, the UAV at (0, 0, h)):
    # one access, one backhaul, one a2g urban, so that this file and that one check each other.
    got = uma_av((0.0, 0.0, 50.0), (1000.0, 0.0, 1.5), "paper", 3.5)[2:]
    assert got == pytest.approx([0.772051870462364, 104.89258495241643, 128.16216396180158, 110.19684196273401], abs=1e-9)
    got = uma_av((0.0, 0.0, 40.0), (600.0, 0.0, 32.0), "paper", 3.5)[2:]
    assert got == pytest.approx([0.8343263881882595, 100.00153760694928, 122.46407855559949, 103.72298789638128], abs=1e-9)
    got = a2g((0.0, 0.0, 50.0), (0.0, 300.0, 1.5), "urban", 3.5)[2:]
    assert got == pytest.approx([0.08858253681737034, 93.98361891614589, 112.98361891614589, 111.30055071661585], abs=1e-9)
