# The 50 m x 50 m tracking site of Table I with 1 m cells (2500 classes). Pair it with the
# shallow-water earth model: `data=tracking50m physics=shallow20m` (experiment=tracking50m does).
defaults:
  - data_schema
  - _self_
name: tracking50m
site_m: [-25.0, 25.0, -25.0, 25.0]   # Table I's tracking site
cell_m: 1.0                          # 1 m cells: 50 x 50 = 2500 classes
resample_positions: false            # one fixed set: the tracking-site localizer of README
