# Back-propagation (MLP) baseline: the flattened array through two 256-wide tanh layers, then the
# softmax. Same data, loop and optimiser (the schema defaults, uwmarl/localization/config.py).
defaults:
  - localizer_schema
  - _self_
name: bp
hidden: [256, 256]     # two hidden layers, the classic BP net
activation: tanh       # the classic BP net's squashing activation
