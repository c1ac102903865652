"""The motor side: the two-link arm, force-field primitives, the Brian2↔arm bridge, trajectories and
the higher-order force."""
