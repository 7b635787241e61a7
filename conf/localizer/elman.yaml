# Elman baseline: a tanh RNN (torch.nn.RNN) reading the array sensor by sensor, then the same
# 256-wide fully connected head and softmax as the CNN. Same data, loop and optimiser.
defaults:
  - localizer_schema
  - _self_
name: elman
rnn_hidden: 256
rnn_layers: 1
hidden: [256]
activation: dsoft
epochs: 60            # paper: 100; 60 of fresh positions at this learning rate fit a CPU budget (README)
head: separable       # factorised softmax over columns x rows (README: +2.2 points at equal budget)
batch_size: 256
lr: 3.0e-3            # Table I: 3e-4; measured 10x faster here (README: learning-rate scan)
adam_eps: 1.0e-8
lr_schedule: cosine
