# The 4 km survey site with every target and earth nuisance unknown (drawn per sample): a
# shaft-rate source on any course, over a decade of dipole moment, at any depth a ship or a
# submarine runs, over a seabed and a water depth known only roughly. Each line is a difference
# from survey4km (the schema defaults):
defaults:
  - data_schema
  - _self_
name: survey4km_robust
heading_range_rad: [-3.141592653589793, 3.141592653589793]  # any course
moment_range_am: [0.3, 3.0]                  # log-uniform, a decade around the nominal 1 A m
source_depth_range_m: [3.0, 30.0]            # surface ship to submarine (nominal 5 m)
water_depth_range_m: [45.0, 55.0]            # +-10 % around the nominal 50 m
seabed_conductivity_range_s_per_m: [0.5, 2.0]  # sediment, log-uniform (nominal 1 S/m)
n_nuisance_models: 16                        # earth models (water depth, seabed, source depth)
