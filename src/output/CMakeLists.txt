# Results of a solve written out: the lit scene as glTF. Depends only on the
# public Solution interface (include/hrad/solver.h), not on the solver.
hrad_module(hrad_output hrad_scene hrad_visibility hrad_transport hrad_util)
