# The paper's CNN (Sec IV-A, Table I): 4x4 kernels in layers 1-2, 8x8 in layers 3-5, max pooling,
# one 256-wide fully connected layer, DSoft activation (eq 30), Adam lr 3e-4, eps 1e-8.
defaults:
  - localizer_schema
  - _self_
name: cnn
channels: [32, 32, 64, 64, 64]
kernels: [4, 4, 8, 8, 8]
pool: [false, true, false, true, false]
hidden: [256]
activation: dsoft
epochs: 60            # paper: 100; 60 of fresh positions at this learning rate fit a CPU budget (README)
head: separable       # factorised softmax over columns x rows (README: +2.2 points at equal budget)
batch_size: 256
lr: 3.0e-3            # Table I: 3e-4; measured 10x faster here (README: learning-rate scan)
adam_eps: 1.0e-8
lr_schedule: cosine
