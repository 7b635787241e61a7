"""Bad input to the forward model: a one-line ValueError naming the argument."""

import math

import pytest
import torch

from uwmarl.physics import FieldTable, hed_field

REC = torch.tensor([[100.0, 0.0, 50.0]], dtype=torch.float64)
SRC = torch.tensor([0.0, 0.0, 5.0], dtype=torch.float64)
KW = dict(freq=5.0, depth=(0.0, 50.0), conductivity=(1e-8, 3.33, 1.0))


def _call(**over):
    kw = {**KW, "src": SRC, "rec": REC, **over}
    src, rec = kw.pop("src"), kw.pop("rec")
    return hed_field(src, rec, **kw)


@pytest.mark.parametrize(
    "over, word",
    [
        ({"freq": 0.0}, "freq"),
        ({"freq": -5.0}, "freq"),
        ({"freq": math.nan}, "freq"),
        ({"conductivity": (1e-8, 0.0, 1.0)}, "conductivity[1]"),
        ({"conductivity": (1e-8, 3.33)}, "conductivity"),
        ({"depth": (50.0, 0.0)}, "depth"),
        ({"depth": ()}, "depth"),
        ({"src": torch.tensor([0.0, 0.0, -1.0])}, "src"),
        ({"src": torch.tensor([0.0, 0.0, 60.0])}, "src"),
        ({"rec": torch.tensor([[0.0, 0.0, 51.0]])}, "rec"),
        ({"src": torch.tensor([0.0, math.nan, 5.0])}, "src"),
        ({"src": torch.tensor([0.0, 5.0])}, "src"),
        ({"rec": torch.tensor([0.0, 0.0, 50.0])}, "rec"),
        ({"rec": torch.tensor([[0.0, 0.0, 5.0]])}, "src"),
        ({"heading": math.inf}, "heading"),
        ({"moment": torch.ones(3)}, "moment"),
        ({"method": "magic"}, "method"),
    ],
)
def test_bad_input_names_the_argument(over, word):
    with pytest.raises(ValueError) as exc:
        _call(**over)
    msg = str(exc.value)
    assert word in msg and "\n" not in msg


def test_table_rejects_offsets_beyond_r_max():
    table = FieldTable(REC, source_depth=5.0, r_max=500.0, **KW)
    with pytest.raises(ValueError, match="r_max"):
        table(torch.tensor([2000.0, 0.0], dtype=torch.float64))


def test_table_rejects_bad_source_depth():
    with pytest.raises(ValueError, match="source_depth"):
        FieldTable(REC, source_depth=80.0, **KW)
