"""ccpp_bringup: launch files, parameter files, RViz and Foxglove layouts, the Fast DDS profile."""
