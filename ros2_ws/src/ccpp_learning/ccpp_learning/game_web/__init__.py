"""ccpp-game: the coverage game in a browser, for people, and the replay of benchmark episodes."""
