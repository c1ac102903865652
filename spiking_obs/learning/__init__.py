"""Learning: the Brian2 actor-critic and its NumPy reference (`reference`), written separately."""
