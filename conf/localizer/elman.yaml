# Elman baseline: a tanh RNN (torch.nn.RNN, 256 hidden, 1 layer) reading the array sensor by
# sensor, then the same 256-wide fully connected head and softmax as the CNN. Same data, loop and
# optimiser (the schema defaults, uwmarl/localization/config.py).
defaults:
  - localizer_schema
  - _self_
name: elman
