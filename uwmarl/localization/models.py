"""The localizer registry: ``cnn`` (the paper's, eqs 26-30), ``elman`` and ``bp`` baselines.

Every model maps a sensor-array image ``x`` float32 ``(B, C, H, W)`` (C field features, H sensor
lines, W sensors per line; see :mod:`~uwmarl.localization.features`) to cell logits
``(B, n_classes)``; the softmax (eq 28) and cross-entropy (eq 29) live in the loss. Each starts
with :class:`InputNorm`, whose per-channel statistics are fitted on the training split and saved
with the weights, so a checkpoint is self-contained.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch import nn

from uwmarl.localization.dsoft import DSoft
from uwmarl.utils.errors import ConfigError

ACTIVATIONS: dict[str, Callable[[], nn.Module]] = {
    "dsoft": DSoft,
    "relu": nn.ReLU,
    "tanh": nn.Tanh,
    "sigmoid": nn.Sigmoid,
    "softsign": nn.Softsign,
}


def activation(name: str) -> nn.Module:
    if name not in ACTIVATIONS:
        raise ConfigError(
            f"unknown localizer.activation '{name}'; choose from {sorted(ACTIVATIONS)}"
        )
    return ACTIVATIONS[name]()


class InputNorm(nn.Module):
    """Per-channel standardisation ``(x - mean) / std`` of ``(B, C, H, W)`` inputs."""

    def __init__(self, n_channels: int) -> None:
        super().__init__()
        self.register_buffer("mean", torch.zeros(1, n_channels, 1, 1))
        self.register_buffer("std", torch.ones(1, n_channels, 1, 1))

    @torch.no_grad()
    def fit(self, x: torch.Tensor) -> None:
        """Set the statistics from training inputs ``(N, C, H, W)``."""
        self.mean.copy_(x.mean(dim=(0, 2, 3), keepdim=True))
        self.std.copy_(x.std(dim=(0, 2, 3), keepdim=True).clamp_min(1e-6))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std


class SeparableLogits(nn.Module):
    """Cell logits ``z[iy * nx + ix] = a[ix] + b[iy]`` from ``nx + ny`` linear outputs.

    The softmax over all cells (eq 28) then factorises into a softmax over columns times one over
    rows: far fewer output weights (80 instead of 1600 rows for 40 x 40 cells), and every sample
    trains the column and row boundaries it lies between.
    """

    def __init__(self, n_in: int, grid_shape: tuple[int, int]) -> None:
        super().__init__()
        self.ny, self.nx = grid_shape
        self.linear = nn.Linear(n_in, self.nx + self.ny)
        self.factored = False  # True: forward gives the (N, nx + ny) column and row logits

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        ab = self.linear(h)
        if self.factored:
            return ab
        a, b = ab[:, : self.nx], ab[:, self.nx :]
        return (b[:, :, None] + a[:, None, :]).flatten(1)

    @contextlib.contextmanager
    def factored_outputs(self):
        """Inside: ``forward`` gives the factored logits (for :meth:`loss_and_hits`); the full
        logits again on leaving, whatever happens inside."""
        self.factored = True
        try:
            yield self
        finally:
            self.factored = False

    def loss_and_hits(self, ab: torch.Tensor, labels: torch.Tensor):
        """The cross-entropy of the cell softmax from the factored logits ``ab`` (mean over the
        batch) and which predictions hit their cell. The softmax factorises, so
        ``-log q[iy * nx + ix] = CE(a, ix) + CE(b, iy)`` exactly, and the most probable cell is
        (argmax a, argmax b): the loss and accuracy of the full logits at O(nx + ny) cost instead
        of O(nx ny)."""
        a, b = ab[:, : self.nx], ab[:, self.nx :]
        ix, iy = labels % self.nx, labels // self.nx
        loss = nn.functional.cross_entropy(a, ix) + nn.functional.cross_entropy(b, iy)
        return loss, (a.argmax(-1) == ix) & (b.argmax(-1) == iy)


HEADS = ("dense", "separable")


def _mlp(
    n_in: int,
    hidden: list[int],
    n_out: int,
    act: str,
    head: str = "dense",
    grid_shape: tuple[int, int] | None = None,
) -> nn.Sequential:
    """Fully connected layers (eqs 26-27) ending in the softmax layer's logits (eq 28).

    ``head="dense"``: one linear output per cell (the paper); ``"separable"``:
    :class:`SeparableLogits` over the ``grid_shape`` = (ny, nx) cells.
    """
    if head not in HEADS:
        raise ConfigError(f"unknown localizer.head '{head}'; choose from {HEADS}")
    layers: list[nn.Module] = []
    for h in hidden:
        layers += [nn.Linear(n_in, h), activation(act)]
        n_in = h
    if head == "separable":
        if grid_shape is None or grid_shape[0] * grid_shape[1] != n_out:
            raise ConfigError("localizer.head=separable needs the label grid's shape")
        layers.append(SeparableLogits(n_in, grid_shape))
    else:
        layers.append(nn.Linear(n_in, n_out))
    return nn.Sequential(*layers)


class Localizer(nn.Module):
    """Base of the registered models: :class:`InputNorm`, the model's own layers, then the fully
    connected layers and softmax layer of :func:`_mlp` (``hidden``, ``activation``, ``head``,
    ``grid_shape``).

    A subclass builds its layers in :meth:`build_body` from ``(C, H, W)`` inputs and its own
    constructor keys, and returns the width of the features it hands to the head; the head is
    stored as ``head_attr`` (the name its checkpoints' keys use).
    """

    head_attr = "head"

    def __init__(
        self,
        input_shape: tuple[int, int, int],
        n_classes: int,
        *,
        hidden: list[int],
        activation: str,
        head: str = "dense",
        grid_shape: tuple[int, int] | None = None,
        **body: object,
    ) -> None:
        super().__init__()
        self.norm = InputNorm(input_shape[0])
        n_features = self.build_body(input_shape, activation, **body)
        setattr(self, self.head_attr,
                _mlp(n_features, hidden, n_classes, activation, head, grid_shape))

    def build_body(self, input_shape: tuple[int, int, int], act: str, **body: object) -> int:
        raise NotImplementedError


class CNN(Localizer):
    """Convolution layers with max pooling, then fully connected layers (Sec IV-A, Table I).

    Layer ``i`` is a ``kernels[i]`` square convolution with ``channels[i]`` outputs, stride 1 and
    zero padding that keeps the image size, then the activation, then 2x2 max pooling where
    ``pool[i]``. A kernel or pool longer than the current image along an axis is clipped to it:
    a one-line layout is a 1 x W image, where a 4 x 4 kernel could only ever meet zero padding
    in its other three rows.
    """

    def build_body(
        self,
        input_shape: tuple[int, int, int],
        act: str,
        *,
        channels: list[int],
        kernels: list[int],
        pool: list[bool],
    ) -> int:
        if not (len(channels) == len(kernels) == len(pool)) or not channels:
            raise ConfigError(
                "localizer.channels, localizer.kernels and localizer.pool must have the same "
                f"non-zero length, got {len(channels)}, {len(kernels)}, {len(pool)}"
            )
        c, h, w = input_shape
        layers: list[nn.Module] = []
        for c_out, k, p in zip(channels, kernels, pool):
            kernel = (min(k, h), min(k, w))
            # 'same' output size; even kernels need one more pad on one side (left/top less)
            pad = ((kernel[1] - 1) // 2, kernel[1] // 2, (kernel[0] - 1) // 2, kernel[0] // 2)
            layers += [nn.ZeroPad2d(pad), nn.Conv2d(c, c_out, kernel), activation(act)]
            if p:
                win = (min(2, h), min(2, w))
                layers.append(nn.MaxPool2d(win))
                h, w = h // win[0], w // win[1]
            c = c_out
        self.features = nn.Sequential(*layers)
        return c * h * w

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.features(self.norm(x)).flatten(1))


class Elman(Localizer):
    """Elman network (``torch.nn.RNN``, tanh) reading the array column by column.

    Step ``j`` of the sequence is the ``C * H`` features of sensor ``j`` on every line; the final
    hidden state goes through the fully connected head.
    """

    def build_body(
        self, input_shape: tuple[int, int, int], act: str, *, rnn_hidden: int, rnn_layers: int
    ) -> int:
        c, h, _ = input_shape
        self.rnn = nn.RNN(c * h, rnn_hidden, num_layers=rnn_layers, batch_first=True)
        return rnn_hidden

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.norm(x)
        seq = x.flatten(1, 2).transpose(1, 2)  # (B, W, C*H)
        _, h_n = self.rnn(seq)
        return self.head(h_n[-1])


class BP(Localizer):
    """Back-propagation network: the flattened array through fully connected layers."""

    head_attr = "net"

    def build_body(self, input_shape: tuple[int, int, int], act: str) -> int:
        c, h, w = input_shape
        return c * h * w

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(self.norm(x).flatten(1))


@dataclass(frozen=True)
class ModelEntry:
    """A registered model: its class and the ``localizer.*`` keys its constructor takes."""

    cls: type[Localizer]
    keys: tuple[str, ...]


MODELS: dict[str, ModelEntry] = {
    "cnn": ModelEntry(CNN, ("channels", "kernels", "pool", "hidden", "activation", "head")),
    "elman": ModelEntry(Elman, ("rnn_hidden", "rnn_layers", "hidden", "activation", "head")),
    "bp": ModelEntry(BP, ("hidden", "activation", "head")),
}


def model_kwargs(name: str, settings: object) -> dict:
    """The constructor arguments of model ``name`` picked from ``settings`` (a LocalizerConfig)."""
    entry = _entry(name)
    return {k: getattr(settings, k) for k in entry.keys}


def _entry(name: str) -> ModelEntry:
    if name not in MODELS:
        raise ConfigError(f"unknown localizer '{name}'; choose from {sorted(MODELS)}")
    return MODELS[name]


def build_model(
    name: str,
    *,
    input_shape: tuple[int, int, int],
    n_classes: int,
    grid_shape: tuple[int, int] | None = None,
    **kwargs: object,
) -> nn.Module:
    """Instantiate registered model ``name`` for ``(C, H, W)`` inputs and ``n_classes`` cells
    (``grid_shape`` = (ny, nx), needed by the separable head). Keys a model does not take are
    ignored; missing ones take the constructor's default."""
    entry = _entry(name)
    kw = {k: kwargs[k] for k in entry.keys if k in kwargs}
    return entry.cls(tuple(input_shape), n_classes, grid_shape=grid_shape, **kw)
