"""ccpp_common: the parameter helper and node main() shared by the ccpp nodes."""
