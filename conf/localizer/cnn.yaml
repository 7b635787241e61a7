# The paper's CNN (Sec IV-A, Table I): 4x4 kernels in layers 1-2, 8x8 in layers 3-5, max pooling,
# one 256-wide fully connected layer, DSoft activation (eq 30), Adam eps 1e-8, batch 256.
# Every value is the schema default (uwmarl/localization/config.py), which also holds the recipe
# the three models share: 60 epochs, separable softmax head, lr 3e-3 with cosine decay (README).
defaults:
  - localizer_schema
  - _self_
