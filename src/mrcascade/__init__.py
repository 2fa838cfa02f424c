"""mrcascade: an open replication of Yu, Guo, Xu, Zhang, Lin (2024), a cascaded control strategy for
MR dampers based on a Hammerstein model (Mech. Syst. Signal Process., doi:10.1016/j.ymssp.2024.111748)."""

from ._numba_cache import use_source_keyed_cache as _use_source_keyed_cache

_use_source_keyed_cache()
