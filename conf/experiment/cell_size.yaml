# @package _global_
# Cell accuracy depends on the cell size: the CNN (10 epochs) and its physics refinement on the
# 4 km site at 10, 25, 50 and 100 m cells (160,000 to 1600 cells, separable head trained on its
# factored loss, the same loss at O(nx + ny) per sample), same data streams; 2000 validation and
# 2000 test positions (the 10 m grid's full softmax is 2000 x 160,000 numbers).
# uwmarl-localize-figures draws accuracy and RMSE against data.cell_m (vs_data.cell_m.png).
#   uwmarl-localize -m +experiment=cell_size
data:
  n_val: 2000
  n_test: 2000
localizer:
  epochs: 10
  factored_loss: true
  n_inversion: 0
hydra:
  sweeper:
    params:
      data.cell_m: 10,25,50,100
