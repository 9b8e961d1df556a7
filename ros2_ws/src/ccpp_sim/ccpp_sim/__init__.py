"""ccpp_sim: kinematic simulator, bag recording and playback."""
