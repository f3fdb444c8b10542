"""Every threshold of the scene world, named once, with where its number comes from (README: "Scene relations").

All distances are in px of the same 800 x 800 workspace as the paper's task; centre distances are between
object centres. The paper fixes only the margin m = 50 px; the others are chosen from the workspace and from
Language-Table's reward modules (its board is about 0.5 m across, so 1 cm there is about 16 px here).
"""

from __future__ import annotations

from nesyctl import relations as rel

WORKSPACE_SIZE = rel.WORKSPACE_SIZE  # C = 800 px, as the paper's task
MIN_OBJECTS, MAX_OBJECTS = 2, 8  # Language-Table uses 4 or 8 blocks, CLEVR-Robot up to 5
OBJECT_RADIUS_PX = 25.0  # an object is drawn in a 50 px square: the paper's margin m, so "beside" is visible
MIN_START_SEPARATION_PX = 80.0  # start centres at least 2 radii + 30 px apart (no two objects touch)
MIN_END_SEPARATION_PX = 55.0  # a goal end position closer than 2 radii + 5 px to another object overlaps it
SIDE_MARGIN_PX = rel.MARGIN_PX  # m = 50 px of the paper's predicate G (Sec. 4.1.1); diagonals: on both axes
NEXT_TO_MAX_PX = 110.0  # next_to: centres at most 2 radii + 60 px apart (Language-Table block2block: < 0.05 m
#                        between block edges, 0.05 m ~ 80 px here; 60 px keeps "touching distance" visible)
AWAY_FROM_MIN_PX = 300.0  # away_from: centres at least 3/8 of the workspace apart (Language-Table "far", 0.25 m
#                          on a ~0.5 m board, is half of it; 300 px is still reachable from the board's centre)
REGION_GRID = 3  # the workspace as a 3 x 3 grid of regions, as Language-Table's 9 absolute locations
REGION_RADIUS_PX = 100.0  # in: the centre within 100 px of its cell's centre (cells are 267 px: regions
#                          stay disjoint; Language-Table uses 0.115 m ~ 180 px on its larger, overlapping grid)
SHIFT_PX = 90.0  # shift_*: at least 90 px from where the object stood when its step began (one step of
#                 delta_max = 100 clears it with 10 px to spare; Language-Table block2relativelocation "near"
#                 is 0.15 m ~ 240 px, but "a little" here is one step)
SHIFT_DIAGONAL_PX = 64.0  # per axis for the diagonal shifts: 90 px along the diagonal
MIN_GOAL_DEPTH_PX = 8.0  # a feasible goal region reaches this far inside the workspace where the controller
#                          aims (its nearest point, OVERSHOOT_PX inside, + 3 px): no sliver along a wall
OVERSHOOT_PX = 5.0  # the controller aims this far inside a goal region (kappa of controller/data.py is 2 px;
#                     the scene controller's final-step error is larger: p95 2-3 px on 19 relations)
HORIZON_PER_STEP = 20  # T per program step: the paper task's T = 20 (its worst case is 8 steps)
MAX_PROGRAM_STEPS = 3  # sequences of 2-3 steps (the scenes issue), conjunctions of 2
