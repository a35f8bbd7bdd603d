"""Adapters to outside simulators: highway-env (:mod:`muacp.adapters.highway`) and CARLA
(:mod:`muacp.adapters.carla_bridge`). Each is an optional extra; importing one without its
simulator installed raises ``ImportError``, except :mod:`muacp.adapters.gym_registration`,
which ``import muacp`` runs and which imports nothing outside the standard library."""
