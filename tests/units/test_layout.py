"""Sensor layout and label grid: positions and cell indices."""

import torch

from uwmarl.localization.layout import LabelGrid, sensor_positions

SITE = [-2000.0, 2000.0, -2000.0, 2000.0]


def test_one_line_of_40_has_a_100m_pitch_on_the_seafloor():
    rec = sensor_positions(site_m=SITE, n_lines=1, sensors_per_line=40, line_y_m=None,
                           seafloor_m=50.0)
    assert rec.shape == (40, 3) and rec.dtype == torch.float64
    torch.testing.assert_close(rec[:, 0], torch.arange(-1950.0, 2000.0, 100.0, dtype=torch.float64))
    assert (rec[:, 1] == 0).all() and (rec[:, 2] == 50).all()


def test_lines_are_row_major_and_evenly_spaced():
    rec = sensor_positions(site_m=SITE, n_lines=4, sensors_per_line=3, line_y_m=None,
                           seafloor_m=20.0).view(4, 3, 3)
    torch.testing.assert_close(rec[:, 0, 1], torch.tensor([-1500.0, -500, 500, 1500],
                                                           dtype=torch.float64))
    assert (rec[0, :, 1] == rec[0, 0, 1]).all()


def test_grid_index_and_centres_round_trip():
    grid = LabelGrid.build(SITE, 100.0)
    assert (grid.nx, grid.ny, grid.n_classes) == (40, 40, 1600)
    c = grid.centres()
    assert torch.equal(grid.index(c), torch.arange(1600))
    corners = torch.tensor([[-2000.0, -2000.0], [2000.0, 2000.0], [-1950.01, -1900.0]])
    assert grid.index(corners).tolist() == [0, 1599, 40]
