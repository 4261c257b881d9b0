"""The controller side's LeafSystems, one per module: the per-tick
operational-space model, the velocity estimators (observer (3.3)-(3.4),
backward difference (3.64)), the task reference source, the task-space
controllers on one shared base (ch. 3-9), the friction adapter (5.53), (6.5),
(7.43), the impact switch (8.46)-(8.51) and the command latch. Each system's
docstring opens with its equations; the laws are pure functions beside it."""
