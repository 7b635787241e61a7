# @package _global_
# Cell accuracy depends on the cell size: the CNN (10 epochs) and its physics refinement on the
# 4 km site at 10, 25, 50 and 100 m cells (40,000 to 1600 cells, separable head), same data
# streams; uwmarl-localize-figures draws accuracy and RMSE against data.cell_m (vs_data.cell_m.png).
#   uwmarl-localize -m +experiment=cell_size
localizer:
  epochs: 10
  n_inversion: 0
hydra:
  sweeper:
    params:
      data.cell_m: 10,25,50,100
