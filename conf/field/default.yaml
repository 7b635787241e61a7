# The field along the sensor line at 401 source positions, plotted. Every value is the schema
# default (FieldConfig in uwmarl/config.py).
defaults:
  - field_schema
  - _self_
