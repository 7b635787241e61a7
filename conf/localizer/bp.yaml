# Back-propagation (MLP) baseline: the flattened array through two 256-wide tanh layers (the
# classic BP net's squashing activation), then the softmax. Same data, loop and optimiser.
defaults:
  - localizer_schema
  - _self_
name: bp
hidden: [256, 256]
activation: tanh
epochs: 60            # paper: 100; 60 of fresh positions at this learning rate fit a CPU budget (README)
head: separable       # factorised softmax over columns x rows (README: +2.2 points at equal budget)
batch_size: 256
lr: 3.0e-3            # Table I: 3e-4; measured 10x faster here (README: learning-rate scan)
adam_eps: 1.0e-8
lr_schedule: cosine
