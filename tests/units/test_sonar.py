"""Sonar (eqs 6-10, 12): values at documented points and the ranges the defaults are chosen for."""

from __future__ import annotations

import math

import pytest
import torch

from tests.helpers import make
from uwmarl.envs import sonar
from uwmarl.envs.config import SonarConfig


def test_thorp_absorption_at_documented_points():
    # eq 8 by hand: f = 1 kHz -> 0.11/2 + 44/4101 + 2.75e-4 + 0.003
    assert sonar.thorp_absorption_db_per_km(1.0) == pytest.approx(
        0.055 + 44 / 4101 + 2.75e-4 + 0.003, rel=1e-12
    )
    # f = 20 kHz -> 4.1338 dB/km; f = 100 kHz -> ~34.1 dB/km (textbook Thorp values)
    assert sonar.thorp_absorption_db_per_km(20.0) == pytest.approx(4.13384, abs=1e-4)
    assert sonar.thorp_absorption_db_per_km(100.0) == pytest.approx(34.07, abs=0.05)


def test_transmission_loss_eq7_units_and_clamp():
    d = torch.tensor([0.1, 1.0, 10.0, 1000.0], dtype=torch.float64)
    tl = sonar.transmission_loss_db(d, 20.0)
    a = sonar.thorp_absorption_db_per_km(20.0)
    # d in m, a in dB/km: 1000 m adds exactly a(f) dB
    assert tl[3].item() == pytest.approx(60.0 + a, rel=1e-12)
    assert tl[2].item() == pytest.approx(20.0 + 10 * a * 1e-3, rel=1e-12)
    assert tl[0].item() == tl[1].item() == pytest.approx(a * 1e-3)  # clamped at 1 m


def test_noise_components_eq10_and_power_sum_eq9():
    c = sonar.noise_components_db(20.0, 0.5, 5.0)
    lg = math.log10
    assert c["turbulence"] == pytest.approx(17 - 30 * lg(20))
    assert c["shipping"] == pytest.approx(30 + 10 + 26 * lg(20) - 60 * lg(20.03))
    assert c["wind"] == pytest.approx(50 + 7.5 * math.sqrt(5) + 20 * lg(20) - 40 * lg(20.4))
    assert c["thermal"] == pytest.approx(-15 + 20 * lg(20))
    nl = sonar.ambient_noise_db(20.0, 0.5, 5.0)
    # summed as powers: above the loudest term, below it + 10 log10(4); NOT the dB sum
    loud = max(c.values())
    assert loud < nl < loud + 10 * lg(4)
    assert nl == pytest.approx(10 * lg(sum(10 ** (v / 10) for v in c.values())))
    assert nl == pytest.approx(40.41, abs=0.01)
    # equal components add 3 dB
    assert 10 * lg(2 * 10 ** (c["wind"] / 10)) == pytest.approx(c["wind"] + 3.0103, abs=1e-3)


def test_echo_margin_and_link_snr_eq6_eq12():
    d = torch.tensor([5.0], dtype=torch.float64)
    tl = sonar.transmission_loss_db(d, 20.0).item()
    em = sonar.echo_margin_db(
        d, f_khz=20.0, source_level_db=100, target_strength_db=-5, noise_db=40,
        directivity_db=10, threshold_db=10,
    ).item()  # fmt: skip
    assert em == pytest.approx(100 - 2 * tl - 5 - 40 + 10 - 10)
    snr = sonar.link_snr_db(d, f_khz=20.0, source_level_db=100, noise_db=40, directivity_db=10)
    assert snr.item() == pytest.approx(100 - tl - 40 + 10)


def _defaults():
    s = SonarConfig()
    nl = sonar.ambient_noise_db(s.freq_khz, s.shipping, s.wind_mps)
    return s, nl


def test_default_ranges_obstacles_10m_links_35m():
    s, nl = _defaults()
    kw = dict(f_khz=s.freq_khz, source_level_db=s.source_level_db, noise_db=nl,
              directivity_db=s.directivity_index_db)  # fmt: skip
    em = lambda d: sonar.echo_margin_db(  # noqa: E731
        torch.tensor(d), target_strength_db=s.target_strength_db,
        threshold_db=s.detection_threshold_db, **kw,
    ).item()  # fmt: skip
    assert em(9.5) > 0 > em(10.5)
    snr = lambda d: sonar.link_snr_db(torch.tensor(d), **kw).item()  # noqa: E731
    assert snr(34.0) >= s.detection_threshold_db > snr(36.5)
    r_det = sonar.detection_range_m(target_strength_db=s.target_strength_db,
                                    threshold_db=s.detection_threshold_db, **kw)  # fmt: skip
    r_link = sonar.link_range_m(threshold_db=s.detection_threshold_db, **kw)
    assert r_det == pytest.approx(10.0, abs=0.3)
    assert r_link == pytest.approx(35.0, abs=1.0)
    assert em(r_det) == pytest.approx(0.0, abs=1e-6)


def test_env_detection_is_eq6_and_links_cut_at_dt():
    env = make(num_envs=1, n_agents=2)
    s, nl = _defaults()
    d = torch.linspace(0.0, 20.0, 401)
    em = sonar.echo_margin_db(
        d, f_khz=s.freq_khz, source_level_db=s.source_level_db,
        target_strength_db=s.target_strength_db, noise_db=nl,
        directivity_db=s.directivity_index_db, threshold_db=s.detection_threshold_db,
    )  # fmt: skip
    assert torch.equal(em >= 0, d <= env.detection_range_m)
    # two AUVs 34 m apart are linked, 36.5 m apart are not
    for gap, linked in ((34.0, True), (36.5, False)):
        env._eta = torch.tensor([[[-17.0, 0.0, 0.0], [-17.0 + gap, 0.0, 0.0]]])
        geo = env._geometry(env._sim())
        assert bool(geo["adj"][0, 0, 1] > 0) is linked
        assert bool(geo["lambda2"][0] > 0) is linked
