"""The 122 tokens AIpparel adds to a language model's vocabulary (the original's names)."""

from __future__ import annotations

PATTERN_START = "<pattern_start>"
PATTERN_END = "<pattern_end>"
PANEL_START = "<panel_start>"
PANEL_END = "<panel_end>"

MOVE = "<pattern_cmd_MOVE>"
#: edge kind -> (command, closing command). A closing command ends at vertex 0.
EDGE_COMMANDS = {
    "line": ("<pattern_cmd_LINE>", "<pattern_cmd_CLINE>"),
    "quadratic": ("<pattern_cmd_CURVE>", "<pattern_cmd_CCURVE>"),
    "cubic": ("<pattern_cmd_CUBIC>", "<pattern_cmd_CCUBIC>"),
    "circle": ("<pattern_cmd_ARC>", "<pattern_cmd_CARC>"),
}
COMMANDS = [MOVE] + [c for pair in EDGE_COMMANDS.values() for c in pair]  # 9

N_STITCH_TAGS = 108
STITCH_TAGS = [f"<stitch_tag_{i}>" for i in range(N_STITCH_TAGS)]
STITCH_NULL = "<stitch_tag_null>"

STRUCTURE = [PATTERN_START, PATTERN_END, PANEL_START, PANEL_END]
ALL_TOKENS = STRUCTURE + COMMANDS + STITCH_TAGS + [STITCH_NULL]  # 4 + 9 + 108 + 1 = 122

#: command -> (edge kind, closing?)
COMMAND_KIND = {
    cmd: (kind, i == 1) for kind, pair in EDGE_COMMANDS.items() for i, cmd in enumerate(pair)
}

#: the parameter channels each edge command uses, in the 8-channel layout
#: [0:2] end point, [2:4] first control, [4:6] second control, [6:8] arc apex
EDGE_CHANNELS = {
    "<pattern_cmd_LINE>": (0, 1),
    "<pattern_cmd_CLINE>": (),
    "<pattern_cmd_CURVE>": (0, 1, 2, 3),
    "<pattern_cmd_CCURVE>": (2, 3),
    "<pattern_cmd_CUBIC>": (0, 1, 2, 3, 4, 5),
    "<pattern_cmd_CCUBIC>": (2, 3, 4, 5),
    "<pattern_cmd_ARC>": (0, 1, 6, 7),
    "<pattern_cmd_CARC>": (6, 7),
}
MOVE_CHANNELS = (0, 1, 2, 3, 4, 5, 6)  # universal translation (3) + quaternion (x, y, z, w)
N_CHANNELS = 8

assert len(ALL_TOKENS) == 122
