# The paper's 4000 m x 4000 m survey site with one line of 40 seafloor sensors along x (Sec V-B):
# 100 m cells (40 x 40 = 1600 labels), eq 16 noise at 10 %, 100k fresh positions every epoch.
# Every value is the schema default (DataConfig in uwmarl/config.py).
defaults:
  - data_schema
  - _self_
